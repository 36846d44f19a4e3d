// bench_eigen_cg.cpp — the implicit step's linear solve by Eigen's ConjugateGradient against
// partsim's hand-written CG (solvers/implicit_euler.cpp), side by side in one process.
// Both solve Baraff & Witkin's filtered system S A S Δv = S b of the same cloth
// (bench_util.h's clothWorld: pinned corners, gravity, dt = 1/60 s) at the same relative
// residual, with the same preconditioner (block Jacobi, or multilevel: solvers/
// block_jacobi.h, multilevel_preconditioner.h) and no warm start (Eigen's CG starts from 0 as
// partsim's does without one). Eigen's CG gets A matrix-free (ImplicitSystem::systemProduct,
// Eigen's "matrix-free solver" pattern) and the preconditioner as a custom class. The
// partsim defaults (multilevel + warm start) are printed as a third row for reference.
// Per configuration: ms per step (median of 3 interleaved runs), CG iterations per step, and
// the largest node distance between the two solvers' cloths at the end.
// Usage: bench_eigen_cg [NU ...]   (default: 32 64 128). Single-threaded.
#include <Eigen/Core>
#include <Eigen/IterativeLinearSolvers>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

#include "bench_util.h"
#include "core/parallel.h"
#include "solvers/block_jacobi.h"
#include "solvers/eigen_view.h"
#include "solvers/implicit_euler.h"
#include "solvers/multilevel_preconditioner.h"

namespace bench_cg {
class StepMatrix;
}

namespace Eigen::internal {
// The step matrix is used like a sparse matrix (Eigen's matrix-free example).
template <>
struct traits<bench_cg::StepMatrix> : public traits<Eigen::SparseMatrix<double>> {};
}  // namespace Eigen::internal

namespace bench_cg {

using partsim::ImplicitSystem;

// S A S as an Eigen operator: systemProduct (the cached linearisation), then the filter S.
// The CG's directions are filtered already (b and the preconditioned residuals are).
class StepMatrix : public Eigen::EigenBase<StepMatrix> {
 public:
  using Scalar = double;
  using RealScalar = double;
  using StorageIndex = int;
  enum {
    ColsAtCompileTime = Eigen::Dynamic,
    MaxColsAtCompileTime = Eigen::Dynamic,
    IsRowMajor = false
  };
  explicit StepMatrix(ImplicitSystem& sys) : sys_(&sys) {}
  Eigen::Index rows() const { return static_cast<Eigen::Index>(3 * sys_->particleCount()); }
  Eigen::Index cols() const { return rows(); }
  template <typename Rhs>
  Eigen::Product<StepMatrix, Rhs, Eigen::AliasFreeProduct> operator*(
      const Eigen::MatrixBase<Rhs>& x) const {
    return Eigen::Product<StepMatrix, Rhs, Eigen::AliasFreeProduct>(*this, x.derived());
  }
  // out = S A p.
  void apply(const double* p, double* out) const {
    sys_->systemProduct(p, out);
    sys_->filter(out);
  }
  ImplicitSystem& system() const { return *sys_; }

 private:
  ImplicitSystem* sys_;
};

// Block Jacobi (optionally + the multilevel correction), applied as S P S: the preconditioner
// class Eigen's ConjugateGradient takes as its second template argument.
class PartsimPreconditioner {
 public:
  using StorageIndex = int;
  enum { ColsAtCompileTime = Eigen::Dynamic, MaxColsAtCompileTime = Eigen::Dynamic };
  static bool multilevel;  // which of the two (set before compute)

  PartsimPreconditioner() = default;
  template <typename M>
  explicit PartsimPreconditioner(const M& a) {
    compute(a);
  }
  template <typename M>
  PartsimPreconditioner& analyzePattern(const M&) {
    return *this;
  }
  template <typename M>
  PartsimPreconditioner& factorize(const M& a) {
    return compute(a);
  }
  template <typename M>
  PartsimPreconditioner& compute(const M& a) {
    sys_ = &a.system();
    ok_ = blockJacobi_.prepare(*sys_);
    useMultilevel_ = ok_ && multilevel && multilevel_.prepare(*sys_);
    return *this;
  }
  // z = S P S r, into a buffer kept between calls (Eigen's CG copies it into its own).
  template <typename Rhs>
  const Eigen::VectorXd& solve(const Eigen::MatrixBase<Rhs>& r) const {
    const Eigen::Ref<const Eigen::VectorXd> rv(r);
    z_.resize(rv.size());
    blockJacobi_.apply(rv.data(), z_.data());
    if (useMultilevel_) multilevel_.addCorrection(rv.data(), z_.data());
    sys_->filter(z_.data());
    return z_;
  }
  Eigen::ComputationInfo info() const { return ok_ ? Eigen::Success : Eigen::NumericalIssue; }

 private:
  ImplicitSystem* sys_ = nullptr;
  partsim::BlockJacobi blockJacobi_;
  partsim::MultilevelPreconditioner multilevel_;
  bool ok_ = false, useMultilevel_ = false;
  mutable Eigen::VectorXd z_;
};
bool PartsimPreconditioner::multilevel = false;

// implicit_euler.cpp's step (eq. 6, B&W 1998), with Eigen's CG for the solve. No collider
// crossings (the bench cloth has no collider) and no warm start.
class EigenCgStep final : public partsim::Integrator {
 public:
  EigenCgStep(double tolerance, int maxIterations) {
    cg_.setTolerance(tolerance);
    cg_.setMaxIterations(maxIterations);
  }
  std::string_view name() const override { return "implicit-euler (Eigen CG)"; }
  bool stepsBlockwise() const override { return false; }
  long long linearSolveIterations() const override { return iterations_; }
  void step(partsim::OdeSystem& base, double h) override {
    auto& sys = dynamic_cast<ImplicitSystem&>(base);
    const std::size_t n3 = 3 * sys.particleCount();
    s_.resize(2 * n3);
    f0_.resize(n3);
    kv_.resize(n3);
    sys.getState(s_.data());
    sys.forceEval(f0_.data());
    ++derivEvals_;
    if (!sys.prepareSystem(h, kv_.data())) std::abort();  // the cloth always has it
    namespace eig = partsim::eig;
    Eigen::VectorXd b = h * (eig::view(f0_) + h * eig::view(kv_));
    sys.filter(b.data());
    const StepMatrix a(sys);
    cg_.compute(a);
    const Eigen::VectorXd dv = cg_.solve(b);
    iterations_ += cg_.iterations();
    auto x = eig::view(s_.data(), n3), v = eig::view(s_.data() + n3, n3);
    v += dv;
    x += h * v;
    sys.setState(s_.data(), sys.time() + h);
  }

 private:
  Eigen::ConjugateGradient<StepMatrix, Eigen::Lower | Eigen::Upper, PartsimPreconditioner> cg_;
  std::vector<double> s_, f0_, kv_;
  long long iterations_ = 0;
};

}  // namespace bench_cg

namespace Eigen::internal {
// dst += alpha A rhs, through StepMatrix::apply.
template <typename Rhs>
struct generic_product_impl<bench_cg::StepMatrix, Rhs, SparseShape, DenseShape, GemvProduct>
    : generic_product_impl_base<bench_cg::StepMatrix, Rhs,
                                generic_product_impl<bench_cg::StepMatrix, Rhs>> {
  using Scalar = typename Product<bench_cg::StepMatrix, Rhs>::Scalar;
  // dst = A rhs straight into dst (the CG's q = A p), no zeroing and no scaled add.
  template <typename Dest>
  static void evalTo(Dest& dst, const bench_cg::StepMatrix& lhs, const Rhs& rhs) {
    const Eigen::Ref<const Eigen::VectorXd> p(rhs);
    lhs.apply(p.data(), dst.data());
  }
  template <typename Dest>
  static void scaleAndAddTo(Dest& dst, const bench_cg::StepMatrix& lhs, const Rhs& rhs,
                            const Scalar& alpha) {
    const Eigen::Ref<const Eigen::VectorXd> p(rhs);
    Eigen::VectorXd q(p.size());
    lhs.apply(p.data(), q.data());
    dst.noalias() += alpha * q;
  }
};
}  // namespace Eigen::internal

namespace {

using namespace partsim;

enum class Solver { Partsim, Eigen, PartsimDefaults };

std::unique_ptr<World> world(int nu, Solver solver, bool multilevel, double tol) {
  auto w = bench::clothWorld(nu, tol);
  auto& ie = dynamic_cast<ImplicitEuler&>(*w->integrator);
  if (solver == Solver::Eigen) {
    bench_cg::PartsimPreconditioner::multilevel = multilevel;
    w->integrator = std::make_unique<bench_cg::EigenCgStep>(tol, ie.cgMaxIterations());
  } else if (solver == Solver::Partsim) {
    ie.setPreconditioner(multilevel ? ImplicitEuler::Preconditioner::Multilevel
                                    : ImplicitEuler::Preconditioner::BlockJacobi);
    ie.setWarmStart(false);
  }
  return w;
}

double largestDistance(const World& a, const World& b) {
  double d = 0.0;
  for (std::size_t i = 0; i + 2 < a.particles.x.size(); i += 3) {
    double s = 0.0;
    for (int c = 0; c < 3; ++c) s += std::pow(a.particles.x[i + c] - b.particles.x[i + c], 2);
    d = std::max(d, std::sqrt(s));
  }
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  parallel::setThreads(1);
  std::vector<int> sizes;
  for (int i = 1; i < argc; ++i) sizes.push_back(std::atoi(argv[i]));
  if (sizes.empty()) sizes = {32, 64, 128};
  const double tol = 1e-4;
  std::printf(
      "| cloth | preconditioner | solver | steps | ms per step (median of 3) | CG it/step | "
      "largest node distance to partsim's CG |\n|---|---|---|---|---|---|---|\n");
  for (const int nu : sizes) {
    const int steps = nu <= 64 ? 60 : 20;
    for (const bool multilevel : {false, true}) {
      const Solver order[] = {Solver::Partsim, Solver::Eigen, Solver::PartsimDefaults};
      std::vector<double> t[3];
      double iterations[3] = {0, 0, 0}, distance[3] = {0, 0, 0};
      for (int r = 0; r < 3; ++r) {
        std::unique_ptr<World> ref;
        for (int k = 0; k < 3; ++k) {
          if (order[k] == Solver::PartsimDefaults && !multilevel) continue;
          auto w = world(nu, order[k], multilevel, tol);
          const double t0 = bench::now();
          for (int s = 0; s < steps; ++s) w->step(1.0 / 60);
          t[k].push_back((bench::now() - t0) / steps);
          iterations[k] = static_cast<double>(w->integrator->linearSolveIterations()) / steps;
          if (k == 0)
            ref = std::move(w);
          else
            distance[k] = largestDistance(*ref, *w);
        }
      }
      for (int k = 0; k < 3; ++k) {
        if (t[k].empty()) continue;
        const char* who = k == 0   ? "partsim CG (hand-written)"
                          : k == 1 ? "Eigen ConjugateGradient"
                                   : "partsim CG, + warm start (the defaults)";
        std::printf("| %d×%d | %s | %s | %d | %.3f | %.1f | %.2g m |\n", nu, nu,
                    multilevel ? "multilevel" : "block Jacobi", who, steps,
                    1e3 * bench::median(t[k]), iterations[k], distance[k]);
        std::fflush(stdout);
      }
    }
  }
  return 0;
}
