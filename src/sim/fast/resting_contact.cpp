// resting_contact.cpp — the resting-contact loops of resting_contact.h. Each step names the
// reference statement it computes (particle_system.cpp: applyContactForces, applyFriction;
// collider.cpp: PlaneCollider::collideEach, respond, addRestingContact), inlined, for one
// surface per particle.
#include "sim/fast/resting_contact.h"

#include <algorithm>
#include <cmath>

namespace partsim::fast {
namespace {

using Contact = ParticleState::Contact;

// The contact force of one resting particle (contact k, velocity vi) on its accumulator fi,
// and the flags applyContactForces sets (pressed, sticking).
[[gnu::always_inline]] inline void contactForce(const Contact& k, const double* vi, double stick2,
                                                double* fi, std::uint8_t& pressed,
                                                std::uint8_t& sticking) {
  const double n0 = k.normal[0], n1 = k.normal[1], n2 = k.normal[2];
  const double fn = fi[0] * n0 + fi[1] * n1 + fi[2] * n2;
  pressed = fn < 0.0;
  if (fn >= 0.0) {  // pulled off the surface: no contact force
    sticking = 0;
    return;
  }
  fi[0] -= fn * n0;  // the contact force cancels f_n
  fi[1] -= fn * n1;
  fi[2] -= fn * n2;
  if (!(k.friction > 0.0f)) return;
  // Coulomb friction (applyFriction), limit = mu N with N = -f_n.
  const double limit = k.friction * -fn;
  const double vn = vi[0] * n0 + vi[1] * n1 + vi[2] * n2;
  const double t0 = vi[0] - vn * n0, t1 = vi[1] - vn * n1, t2 = vi[2] - vn * n2;
  const double vt2 = t0 * t0 + t1 * t1 + t2 * t2;
  const double ft2 = fi[0] * fi[0] + fi[1] * fi[1] + fi[2] * fi[2];
  if (vt2 < stick2 && ft2 <= limit * limit) {  // static friction holds
    fi[0] = fi[1] = fi[2] = 0.0;
    sticking = 1;
    return;
  }
  sticking = 0;
  if (vt2 > 0.0) {  // kinetic: mu N against the sliding
    const double s = limit / std::sqrt(vt2);
    fi[0] -= s * t0;
    fi[1] -= s * t1;
    fi[2] -= s * t2;
    return;
  }
  const double len = std::sqrt(ft2);  // not moving: mu N against f_t
  if (len > 0.0) {
    const double s = limit / len;
    fi[0] -= s * fi[0];
    fi[1] -= s * fi[1];
    fi[2] -= s * fi[2];
  }
}

struct PlaneLoop {
  double p[3], n[3];
  double restitution, friction, restSpeed, stick2;
  float normalF[3], frictionF;
};

void planeLoop(const PlaneLoop& c, std::size_t count, double* x, double* v, const double* w,
               const std::uint8_t* sticking, std::uint8_t* resting, Contact* contact,
               long long& contacts, std::size_t& moved) {
  const double n0 = c.n[0], n1 = c.n[1], n2 = c.n[2], rs = c.restSpeed;
  for (std::size_t i = 0; i < count; ++i) {
    resting[i] = 0;
    double* xi = x + 3 * i;
    const double d = (xi[0] - c.p[0]) * n0 + (xi[1] - c.p[1]) * n1 + (xi[2] - c.p[2]) * n2;
    if (d >= kSurfaceEpsilon || w[i] == 0.0) continue;  // clear of the plane, or pinned
    if (d < 0.0) {                                      // crossed: back onto the surface
      xi[0] -= d * n0;
      xi[1] -= d * n1;
      xi[2] -= d * n2;
      moved += d < -kSurfaceEpsilon;
    }
    ++contacts;
    // respond: v_n and v_T.
    double* vi = v + 3 * i;
    const double vn = vi[0] * n0 + vi[1] * n1 + vi[2] * n2;
    double t0 = vi[0] - vn * n0, t1 = vi[1] - vn * n1, t2 = vi[2] - vn * n2;
    bool rest;
    if (vn > -rs) {  // not an impact: rests if vn < restSpeed, v = v_T if heading in
      rest = vn < rs;
      if (vn < 0.0) vi[0] = t0, vi[1] = t1, vi[2] = t2;
    } else {  // an impact: v' = (1 - friction) v_T + (rest ? 0 : k_r |v_N|) n
      const double outgoing = -c.restitution * vn;
      rest = outgoing < rs;
      const double keep = 1.0 - c.friction, bounce = rest ? 0.0 : outgoing;
      vi[0] = keep * t0 + bounce * n0;
      vi[1] = keep * t1 + bounce * n1;
      vi[2] = keep * t2 + bounce * n2;
      t0 *= keep, t1 *= keep, t2 *= keep;
    }
    if (!rest) continue;
    // addRestingContact (one surface per particle).
    resting[i] = 1;
    Contact& k = contact[i];
    k.normal[0] = c.normalF[0], k.normal[1] = c.normalF[1], k.normal[2] = c.normalF[2];
    k.friction = c.frictionF;
    // Stuck at the last evaluation: the tangential drift stops, v = max(0, vn) n.
    if (sticking[i] && t0 * t0 + t1 * t1 + t2 * t2 < c.stick2) {
      const double up = std::max(0.0, vn);
      vi[0] = up * n0, vi[1] = up * n1, vi[2] = up * n2;
    }
  }
}

}  // namespace

void contactForces(const ParticleSystem& ps, std::size_t begin, std::size_t end, double* f,
                   std::uint8_t* pressed, std::uint8_t* sticking) {
  const std::uint8_t* resting = ps.resting.data() + begin;
  const Contact* contact = ps.contact.data() + begin;
  const double* v = ps.v.data() + 3 * begin;
  const double stick2 = ps.stickSpeed * ps.stickSpeed;
  for (std::size_t i = 0; i < end - begin; ++i)
    if (resting[i]) contactForce(contact[i], v + 3 * i, stick2, f + 3 * i, pressed[i], sticking[i]);
}

double contactPower(const ParticleSystem& ps, std::size_t begin, std::size_t end, const double* f) {
  const std::uint8_t* resting = ps.resting.data() + begin;
  const Contact* contact = ps.contact.data() + begin;
  const double* v = ps.v.data() + 3 * begin;
  const double stick2 = ps.stickSpeed * ps.stickSpeed;
  double power = 0.0;
  for (std::size_t i = 0; i < end - begin; ++i) {
    if (!resting[i]) continue;
    const double* fi = f + 3 * i;
    const double* vi = v + 3 * i;
    double g[3] = {fi[0], fi[1], fi[2]};
    std::uint8_t pressed = 0, sticking = 0;  // as contactPower puts the flags back
    contactForce(contact[i], vi, stick2, g, pressed, sticking);
    power += (g[0] - fi[0]) * vi[0] + (g[1] - fi[1]) * vi[1] + (g[2] - fi[2]) * vi[2];
  }
  return power;
}

CollideCounts collidePlane(const PlaneCollider& plane, ParticleSystem& ps, double restSpeed,
                           std::size_t begin, std::size_t end) {
  PlaneLoop c{};
  for (int k = 0; k < 3; ++k) {
    c.p[k] = plane.point()[static_cast<std::size_t>(k)];
    c.n[k] = plane.normal()[static_cast<std::size_t>(k)];
    c.normalF[k] = static_cast<float>(c.n[k]);
  }
  c.restitution = plane.contactParams().restitution;
  c.friction = plane.contactParams().friction;
  c.frictionF = static_cast<float>(c.friction);
  c.restSpeed = restSpeed;
  c.stick2 = ps.stickSpeed * ps.stickSpeed;
  CollideCounts out;
  // As PlaneCollider::collideRange: groups whose distances are all clearly on the legal side
  // are skipped (their resting flags cleared); the others go through the loop whole.
  constexpr std::size_t kGroup = 32;
  double d[kGroup];
  for (std::size_t g = begin; g < end; g += kGroup) {
    const std::size_t m = std::min(end, g + kGroup) - g;
    const double* q = ps.x.data() + 3 * g;
    for (std::size_t i = 0; i < m; ++i)
      d[i] = (q[3 * i] - c.p[0]) * c.n[0] + (q[3 * i + 1] - c.p[1]) * c.n[1] +
             (q[3 * i + 2] - c.p[2]) * c.n[2];
    bool near = false;
    for (std::size_t i = 0; i < m; ++i) near |= !(d[i] >= kSurfaceEpsilon);
    if (!near) {
      std::fill_n(ps.resting.data() + g, m, std::uint8_t{0});
      continue;
    }
    planeLoop(c, m, ps.x.data() + 3 * g, ps.v.data() + 3 * g, ps.invMass.data() + g,
              ps.sticking.data() + g, ps.resting.data() + g, ps.contact.data() + g, out.contacts,
              out.moved);
  }
  return out;
}

}  // namespace partsim::fast
