// reference_problems.h — small particle systems with closed-form solutions, shared by the
// integrator tests and `partsim study`: each build*() fills an empty World, each *Error()
// is the largest deviation of the state from the solution at the system's current time.
#pragma once

#include "sim/world.h"

namespace partsim::reference {

// Spring oscillator: particle 1 (m = 1) on a spring (ks = 4π², damping kd, rest 1) to the
// pinned particle 0, displaced by A = 0.5 along x; the motion stays 1-D and linear:
//   x(t) − 1 = e^{−γt}(A cos ω_d t + B sin ω_d t),  γ = kd/2,  ω_d = sqrt(ω² − γ²),  B = γA/ω_d,
//   v(t) = −A (ω²/ω_d) e^{−γt} sin ω_d t   (kd = 0: the harmonic oscillator, period 1 s).
constexpr double kSpringOmega = 6.283185307179586, kSpringAmplitude = 0.5, kSpringRest = 1.0;
void buildSpring(World& w, double kd);
// max(|x − x(t)|, |v − v(t)|/ω), and the (zero) transverse motion.
double springError(const ParticleSystem& ps, double kd);

// Projectile with linear drag (m = 0.5, k = 0.8, v0 = (3, 12, −1)) under gravity:
//   v(t) = v∞ + (v0 − v∞) e^{−t/τ},  x(t) = v∞ t + (v0 − v∞) τ (1 − e^{−t/τ}),  τ = m/k, v∞ = g τ.
void buildDrag(World& w);
double dragError(const ParticleSystem& ps);

// Circular orbit: a light particle (m = 1e-3) at r = 1 around a pinned M = 1 under
// Attraction with k = 4π², no softening: speed sqrt(k M / r) = 2π, period 1 s.
constexpr double kOrbitK = 39.47841760435743, kOrbitPeriod = 1.0;
void buildOrbit(World& w);
double orbitRadiusError(const ParticleSystem& ps);  // | |x_planet| − 1 |

// Pendulum released at rest from 90°: a particle (m = 1) held at distance L = 1 from the pivot
// (0, 0, 0) under g = 9.81, starting at (L, 0, 0). Held by a "pivot" constraint (`method`), or,
// with ks > 0, by a stiff spring of rest length L instead (the penalty alternative). Closed
// form (Jacobi's sn): θ(t) = 2 arcsin(k sn(K − ω t | k)), k = sin 45°, ω = √(g/L); period
// 4 K / ω = 2.367842 s.
void buildPendulum(World& w, ConstraintMethod method, double ks = 0.0);
double pendulumError(const ParticleSystem& ps);  // |x − x(t)| (m)
// Jacobi's elliptic sine sn(u | k) (descending Landen / AGM, Abramowitz & Stegun 16.4).
double jacobiSn(double u, double k);

// Bead (m = 0.1) on a vertical circular wire of radius R = 0.8 about (0, R, 0), normal z (its
// lowest point at y = 0, so E = m g R is the swing's energy), released at rest from 90°: max
// off the wire (|C| of its two rows, m).
void buildBead(World& w, ConstraintMethod method);
double beadOffWire(const ParticleSystem& ps);

// Double pendulum: two particles (m = 1) on rods of 1 m from the pivot (0, 2, 0) (hanging, the
// lower one at y = 0), both horizontal at rest at the start (chaotic): energy is the invariant.
void buildDoublePendulum(World& w, ConstraintMethod method);

// Arenstorf orbit (Arenstorf 1963; Hairer, Nørsett & Wanner, Solving ODEs I, §II.0): the
// restricted three-body problem in the frame rotating with the Earth (mass 1 − μ at −μ) and
// the Moon (μ at 1 − μ), μ = 0.012277471, for a particle of mass 1 in the plane z = 0:
//   ẍ = x + 2ẏ − μ'(x + μ)/D1 − μ(x − μ')/D2,   ÿ = y − 2ẋ − μ' y/D1 − μ y/D2,
//   D1 = ((x + μ)² + y²)^{3/2},  D2 = ((x − μ')² + y²)^{3/2},  μ' = 1 − μ,
// from x = 0.994, y = 0, ẋ = 0, ẏ = −2.00158510637908252240537862224: a periodic orbit of
// period T below that passes close to the Moon twice. Energy: the Jacobi integral
// ½|v|² − ½(x² + y²) − μ'/r1 − μ/r2 (the Coriolis force does no work).
constexpr double kArenstorfMu = 0.012277471, kArenstorfPeriod = 17.0652165601579625588917206249;
constexpr double kArenstorfX0 = 0.994, kArenstorfVy0 = -2.00158510637908252240537862224;
void buildArenstorf(World& w);
// Distance in phase space from the start: max(|x − x0|, |v − v0|) (closed form: 0 at t = T).
double arenstorfReturnError(const ParticleSystem& ps);

// Kepler problem with eccentricity e = 0.9: a particle (m = 1) around a pinned M = 1 under
// Attraction k = 1 (GM = 1), semi-major axis a = 1, from the periapsis r = a(1 − e) = 0.1 at
// speed sqrt(GM (1 + e) / (a (1 − e))) = sqrt(19): period 2π, energy −GMm/(2a) = −1/2 for
// ever (the speed at periapsis is 19× that at apoapsis, which explicit steps find hard).
constexpr double kKeplerEccentricity = 0.9, kKeplerPeriod = 6.283185307179586;
constexpr double kKeplerEnergy = -0.5;
void buildKepler(World& w);
double keplerEnergyError(const World& w);  // |E − E_exact| / |E_exact|
// max(|x − x_p|, |v − v_p|) from the periapsis state (closed form: 0 at every t = nT).
double keplerReturnError(const ParticleSystem& ps);

}  // namespace partsim::reference
