// resting_contact.cpp — the resting-contact loops of resting_contact.h. Each step names the
// reference statement it computes (particle_system.cpp: applyContactForces, applyFriction;
// collider.cpp: PlaneCollider::collideEach, respond, addRestingContact); in the plane's loop a
// select (c ? a : b) between computed values stands where the reference branches.
#include "sim/fast/resting_contact.h"

#include <algorithm>
#include <cmath>

#include "core/multiversion.h"

namespace partsim::fast {
namespace {

using Contact = ParticleState::Contact;

void contactLoop(const std::uint8_t* resting, const Contact* contact, const double* v,
                 double stick2, std::size_t n, double* f, std::uint8_t* pressed,
                 std::uint8_t* sticking) {
  for (std::size_t i = 0; i < n; ++i) {
    if (!resting[i]) continue;
    double* fi = f + 3 * i;
    const float* nrm = contact[i].normal;
    const double n0 = nrm[0], n1 = nrm[1], n2 = nrm[2];
    const double fn = fi[0] * n0 + fi[1] * n1 + fi[2] * n2;
    pressed[i] = fn < 0.0;
    if (fn >= 0.0) {  // pulled off the surface: no contact force
      sticking[i] = 0;
      continue;
    }
    fi[0] -= fn * n0;  // the contact force cancels f_n
    fi[1] -= fn * n1;
    fi[2] -= fn * n2;
    if (!(contact[i].friction > 0.0f)) continue;
    // Coulomb friction (applyFriction), limit = mu N with N = -f_n.
    const double limit = contact[i].friction * -fn;
    const double* vi = v + 3 * i;
    const double vn = vi[0] * n0 + vi[1] * n1 + vi[2] * n2;
    const double t0 = vi[0] - vn * n0, t1 = vi[1] - vn * n1, t2 = vi[2] - vn * n2;
    const double vt2 = t0 * t0 + t1 * t1 + t2 * t2;
    const double ft2 = fi[0] * fi[0] + fi[1] * fi[1] + fi[2] * fi[2];
    if (vt2 < stick2 && ft2 <= limit * limit) {  // static friction holds
      fi[0] = fi[1] = fi[2] = 0.0;
      sticking[i] = 1;
      continue;
    }
    sticking[i] = 0;
    if (vt2 > 0.0) {  // kinetic: mu N against the sliding
      const double s = limit / std::sqrt(vt2);
      fi[0] -= s * t0;
      fi[1] -= s * t1;
      fi[2] -= s * t2;
      continue;
    }
    const double len = std::sqrt(ft2);  // not moving: mu N against f_t
    if (len > 0.0) {
      const double s = limit / len;
      fi[0] -= s * fi[0];
      fi[1] -= s * fi[1];
      fi[2] -= s * fi[2];
    }
  }
}

struct PlaneLoop {
  double p[3], n[3];
  double restitution, friction, restSpeed, stick2;
  float normalF[3], frictionF;
};

PARTSIM_MULTIVERSION void planeLoop(const PlaneLoop& c, std::size_t count, double* x, double* v,
                                    const double* w, const std::uint8_t* sticking,
                                    std::uint8_t* resting, Contact* contact, long long& contacts,
                                    std::size_t& moved) {
  const double n0 = c.n[0], n1 = c.n[1], n2 = c.n[2], rs = c.restSpeed;
  long long touched = 0;
  std::size_t crossedCount = 0;
  for (std::size_t i = 0; i < count; ++i) {
    double* xi = x + 3 * i;
    double* vi = v + 3 * i;
    const double x0 = xi[0], x1 = xi[1], x2 = xi[2];
    const double d = (x0 - c.p[0]) * n0 + (x1 - c.p[1]) * n1 + (x2 - c.p[2]) * n2;
    // collideEach: at or below the surface, not pinned.
    const bool acts = !(d >= kSurfaceEpsilon) & (w[i] != 0.0);
    const bool crossed = d < 0.0;  // back onto the surface: x -= d n
    const double y0 = x0 - d * n0, y1 = x1 - d * n1, y2 = x2 - d * n2;
    xi[0] = acts & crossed ? y0 : x0;
    xi[1] = acts & crossed ? y1 : x1;
    xi[2] = acts & crossed ? y2 : x2;
    crossedCount += acts & crossed & (d < -kSurfaceEpsilon);
    touched += acts;
    // respond: v_n, v_T.
    const double u0 = vi[0], u1 = vi[1], u2 = vi[2];
    const double vn = u0 * n0 + u1 * n1 + u2 * n2;
    const double t0 = u0 - vn * n0, t1 = u1 - vn * n1, t2 = u2 - vn * n2;
    // Not an impact (vn > -restSpeed): rests if vn < restSpeed, v = v_T if heading in.
    const bool gentle = vn > -rs;
    const bool inward = vn < 0.0;
    // An impact: v' = (1 - friction) v_T + (rest ? 0 : k_r |v_N|) n.
    const double outgoing = -c.restitution * vn;
    const bool stopsHere = outgoing < rs;
    const double keep = 1.0 - c.friction;
    const double bounce = stopsHere ? 0.0 : outgoing;
    const double kt0 = keep * t0, kt1 = keep * t1, kt2 = keep * t2;
    const double b0 = kt0 + bounce * n0, b1 = kt1 + bounce * n1, b2 = kt2 + bounce * n2;
    const double a0 = gentle ? (inward ? t0 : u0) : b0;
    const double a1 = gentle ? (inward ? t1 : u1) : b1;
    const double a2 = gentle ? (inward ? t2 : u2) : b2;
    const bool rest = gentle ? vn < rs : stopsHere;
    // Resting and stuck at the last evaluation: the tangential drift stops, v = max(0, vn) n.
    const double w0 = gentle ? t0 : kt0, w1 = gentle ? t1 : kt1, w2 = gentle ? t2 : kt2;
    const double vt2 = w0 * w0 + w1 * w1 + w2 * w2;
    const bool stop = rest & (sticking[i] != 0) & (vt2 < c.stick2);
    const double up = 0.0 < vn ? vn : 0.0;  // std::max(0.0, vn)
    const double z0 = up * n0, z1 = up * n1, z2 = up * n2;
    vi[0] = acts ? (stop ? z0 : a0) : u0;
    vi[1] = acts ? (stop ? z1 : a1) : u1;
    vi[2] = acts ? (stop ? z2 : a2) : u2;
    // addRestingContact (one surface per particle).
    const bool marks = acts & rest;
    resting[i] = static_cast<std::uint8_t>(marks);
    Contact& k = contact[i];
    k.normal[0] = marks ? c.normalF[0] : k.normal[0];
    k.normal[1] = marks ? c.normalF[1] : k.normal[1];
    k.normal[2] = marks ? c.normalF[2] : k.normal[2];
    k.friction = marks ? c.frictionF : k.friction;
  }
  contacts += touched;
  moved += crossedCount;
}

}  // namespace

void contactForces(const ParticleSystem& ps, std::size_t begin, std::size_t end, double* f,
                   std::uint8_t* pressed, std::uint8_t* sticking) {
  contactLoop(ps.resting.data() + begin, ps.contact.data() + begin, ps.v.data() + 3 * begin,
              ps.stickSpeed * ps.stickSpeed, end - begin, f, pressed, sticking);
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
