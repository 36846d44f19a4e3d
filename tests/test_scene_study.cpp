// test_scene_study.cpp — `partsim study SCENE.toml` on small scenes written into the test
// folder: the error it measures against its fine-step reference matches an independent
// closed-form computation and shrinks at each integrator's order; the recommendation is the
// cheapest stable run within the tolerance (checked against the CSV it wrote) and its
// [solver] lines are printed; unstable runs are reported and the command still succeeds;
// emitter and velocity-field scenes work; bad flags exit 2 and leave no folder.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "test_helpers.h"

namespace {

namespace fs = std::filesystem;

using Row = std::map<std::string, std::string>;

std::vector<Row> readCsv(const fs::path& path) {
  std::istringstream in(testutil::readFile(path));
  std::string line;
  std::vector<std::string> header;
  std::vector<Row> rows;
  if (!std::getline(in, line)) return rows;
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) header.push_back(c);
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    Row r;
    std::size_t i = 0;
    for (std::string c; std::getline(ls, c, ',') && i < header.size(); ++i) r[header[i]] = c;
    if (line.back() == ',' && i < header.size()) r[header[i]] = "";
    rows.push_back(r);
  }
  return rows;
}

double num(const Row& r, const std::string& key);

// The convergence order between two runs: log(e_a / e_b) / log(h_a / h_b), with the steps
// taken (a whole number per frame).
double orderOf(const Row& a, const Row& b);

double num(const Row& r, const std::string& key) {
  const auto it = r.find(key);
  if (it == r.end() || it->second.empty()) return 0.0;
  return std::stod(it->second);  // "inf" reads as infinity
}

double orderOf(const Row& a, const Row& b) {
  return std::log(num(a, "error_rms") / num(b, "error_rms")) /
         std::log(num(a, "dt_used") / num(b, "dt_used"));
}

const Row* find(const std::vector<Row>& rows, const std::string& integrator, double dt) {
  for (const auto& r : rows)
    if (r.at("integrator") == integrator && std::abs(num(r, "dt") - dt) < 1e-12 * dt) return &r;
  return nullptr;
}

// A harmonic oscillator: particle 1 (m = 1) on a spring ks = 4π² (ω = 2π) to the pinned
// particle 0, displaced by 0.5 along x: x(t) = 1 + 0.5 cos ωt. 10 fps, so dt = 0.01 is
// exactly 10 steps per frame.
const char* kOscillator = R"([scene]
name = "osc"
duration = 5.0
fps = 10
[solver]
integrator = "rk4"
dt = 0.01
[[particle]]
position = [0.0, 0.0, 0.0]
pinned = true
[[particle]]
position = [1.5, 0.0, 0.0]
mass = 1.0
[[spring]]
a = 0
b = 1
ks = 39.47841760435743
kd = 0.0
rest = 1.0
)";

constexpr double kOmega = 6.283185307179586;

// The worst frame's position error of explicit Euler on the oscillator at step h over
// `duration` (fps 10), computed independently of partsim: Euler's update on the linear
// system, against the closed form, at every frame.
double eulerErrorClosedForm(double h, double duration) {
  const int perFrame = static_cast<int>(std::lround(0.1 / h));
  double u = 0.5, v = 0.0, worst = 0.0;
  const int frames = static_cast<int>(std::lround(duration * 10));
  for (int k = 1; k <= frames; ++k) {
    for (int s = 0; s < perFrame; ++s) {
      const double un = u + h * v;
      v -= h * kOmega * kOmega * u;
      u = un;
    }
    worst = std::max(worst, std::abs(u - 0.5 * std::cos(kOmega * 0.1 * k)));
  }
  return worst;
}

// The first frame time at which that error passes `tolerance` (-1: never), independently.
double eulerHorizonClosedForm(double h, double duration, double tolerance) {
  for (int k = 1; k <= static_cast<int>(std::lround(duration * 10)); ++k)
    if (eulerErrorClosedForm(h, 0.1 * k) > tolerance) return 0.1 * k;  // worst so far
  return -1.0;
}

class SceneStudy : public ::testing::Test {
 protected:
  static fs::path tmp(const std::string& name) {
    return testutil::freshDir("scene_study_" + name + "_" + std::to_string(::getpid()));
  }
};

TEST_F(SceneStudy, ErrorMatchesAClosedFormAndShrinksAtEachIntegratorsOrder) {
  const fs::path dir = tmp("order");
  const std::string scene = testutil::writeFile(dir / "osc.toml", kOscillator);
  const auto out = dir / "out";
  const auto r = testutil::run("study '" + scene + "' -o '" + out.string() +
                               "' --quiet --duration 1 --integrators euler,midpoint,rk4,verlet "
                               "--dts 0.02,0.01,0.005");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto rows = readCsv(out / "study.csv");
  ASSERT_EQ(rows.size(), 12u) << r.out;
  // The measured error is the independent one (the reference's own error is far below).
  for (double h : {0.02, 0.01, 0.005}) {
    const Row* e = find(rows, "euler", h);
    ASSERT_TRUE(e);
    EXPECT_NEAR(num(*e, "error_rms"), eulerErrorClosedForm(h, 1.0),
                2e-5 * eulerErrorClosedForm(h, 1.0))
        << h;
  }
  const std::map<std::string, double> order = {
      {"euler", 1.0}, {"midpoint", 2.0}, {"rk4", 4.0}, {"verlet", 2.0}};
  for (const auto& [name, p] : order) {
    const Row* a = find(rows, name, 0.01);
    const Row* b = find(rows, name, 0.005);
    ASSERT_TRUE(a && b) << name;
    EXPECT_NEAR(orderOf(*a, *b), p, name == "euler" ? 0.3 : 0.15) << name;
  }
  const auto ref = readCsv(out / "reference.csv");
  ASSERT_EQ(ref.size(), 1u);
  EXPECT_EQ(ref[0].at("reference"), "rk4");
  EXPECT_NEAR(num(ref[0], "dt"), 0.005 / 8, 1e-15);
  EXPECT_LT(num(ref[0], "check_error_rms"), 1e-2 * num(*find(rows, "rk4", 0.005), "error_rms"));
}

TEST_F(SceneStudy, TheHorizonIsTheFirstFrameWhoseErrorPassesTheTolerance) {
  const fs::path dir = tmp("horizon");
  const std::string scene = testutil::writeFile(dir / "osc.toml", kOscillator);
  const auto out = dir / "out";
  // A tolerance a hair below Euler's error at t = 0.5 s, a new worst frame: the horizon is
  // then that frame, no earlier and no later.
  ASSERT_GT(eulerErrorClosedForm(0.01, 0.5), 1.01 * eulerErrorClosedForm(0.01, 0.4));
  const double tol = (1 - 1e-6) * eulerErrorClosedForm(0.01, 0.5);
  const double want = eulerHorizonClosedForm(0.01, 1.0, tol);
  ASSERT_NEAR(want, 0.5, 1e-12);
  char tolText[64];
  std::snprintf(tolText, sizeof tolText, "%.17g", tol);
  const auto r = testutil::run("study '" + scene + "' -o '" + out.string() +
                               "' --quiet --duration 1 --integrators euler,rk4 --dts 0.01 "
                               "--tolerance " +
                               tolText);
  ASSERT_EQ(r.status, 0) << r.out;
  const auto rows = readCsv(out / "study.csv");
  const Row* e = find(rows, "euler", 0.01);
  const Row* k = find(rows, "rk4", 0.01);
  ASSERT_TRUE(e && k) << r.out;
  EXPECT_NEAR(num(*e, "horizon"), want, 1e-9);
  EXPECT_EQ(k->at("horizon"), "") << "rk4 stays within the tolerance: no horizon";
  EXPECT_CONTAINS(r.out, "; horizon ");  // the summary's euler line
}

TEST_F(SceneStudy, RecommendsTheCheapestStableRunWithinTheToleranceAndPrintsItsSolverLines) {
  const fs::path dir = tmp("recommend");
  const std::string scene = testutil::writeFile(dir / "osc.toml", kOscillator);
  const auto out = dir / "out";
  const double tol = 1e-4;
  const auto r =
      testutil::run("study '" + scene + "' -o '" + out.string() + "' --quiet --tolerance 1e-4");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto rows = readCsv(out / "study.csv");
  // Defaults: every integrator; dt x 4, 2, 1, 1/2, 1/4, 1/8 (dopri5: 6 tolerances).
  std::set<double> dts;
  for (const auto& row : rows)
    if (row.at("integrator") == "euler") dts.insert(num(row, "dt"));
  EXPECT_EQ(dts, (std::set<double>{0.00125, 0.0025, 0.005, 0.01, 0.02, 0.04}));
  EXPECT_EQ(rows.size(), 7u * 6u);
  // Default duration: min(scene duration, 2 s), said in the output.
  EXPECT_NE(r.out.find("Studied the first 2 s of the scene's 5 s"), std::string::npos) << r.out;
  const Row* best = nullptr;
  for (const auto& row : rows) {
    const bool ok = row.at("stable") == "1" && num(row, "error_rms") <= tol;
    EXPECT_EQ(row.at("meets_tolerance"), ok ? "1" : "0") << row.at("integrator");
    if (row.at("recommended") == "1") {
      EXPECT_EQ(best, nullptr) << "two recommended rows";
      best = &row;
    }
  }
  ASSERT_NE(best, nullptr) << r.out;
  EXPECT_EQ(best->at("stable"), "1");
  EXPECT_LE(num(*best, "error_rms"), tol);
  for (const auto& row : rows)
    if (row.at("meets_tolerance") == "1") {
      EXPECT_LE(num(*best, "seconds_per_sim_second"), num(row, "seconds_per_sim_second"))
          << row.at("integrator") << " " << row.at("dt");
    }
  EXPECT_NE(r.out.find("integrator = \"" + best->at("integrator") + "\""), std::string::npos)
      << r.out;
  const std::string line = best->at("integrator") == "dopri5"
                               ? "tolerance = " + best->at("tolerance")
                               : "dt = " + best->at("dt");
  EXPECT_NE(r.out.find("  " + line + "\n"), std::string::npos) << r.out;
  const std::string md = testutil::readFile(out / "study.md");
  EXPECT_NE(md.find("## Recommendation"), std::string::npos);
  EXPECT_NE(md.find("```toml\n[solver]\n"), std::string::npos);
  if (::access("/usr/bin/gnuplot", X_OK) == 0) {
    EXPECT_TRUE(fs::exists(out / "osc.png"));
  }
}

// A small stiff cloth at a frame-sized step under implicit Euler (like scenes/cloth.toml):
// the explicit methods blow up at that step; the study records it and succeeds.
TEST_F(SceneStudy, UnstableRunsAreReportedAndTheStudySucceeds) {
  const fs::path dir = tmp("unstable");
  const std::string scene = testutil::writeFile(dir / "cloth.toml", R"([scene]
name = "tinycloth"
duration = 0.5
fps = 30
[solver]
integrator = "implicit-euler"
dt = 0.0333333333333
[[cloth]]
resolution = [6, 6]
mass = 0.05
ks_structural = 400.0
pins = ["top-corners"]
[[force]]
type = "gravity"
)");
  const auto out = dir / "out";
  const auto r = testutil::run("study '" + scene + "' -o '" + out.string() +
                               "' --quiet --integrators symplectic-euler,rk4,implicit-euler "
                               "--dts 0.0333333333333,0.0005");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto rows = readCsv(out / "study.csv");
  ASSERT_EQ(rows.size(), 6u);
  for (const char* m : {"symplectic-euler", "rk4"}) {
    const Row* big = find(rows, m, 0.0333333333333);
    ASSERT_TRUE(big) << m;
    EXPECT_EQ(big->at("stable"), "0") << m;
    EXPECT_EQ(big->at("status"), "unstable") << m;
    EXPECT_TRUE(std::isinf(num(*big, "error_rms"))) << m;
    const Row* small = find(rows, m, 0.0005);
    ASSERT_TRUE(small) << m;
    EXPECT_EQ(small->at("stable"), "1") << m;
  }
  const Row* ie = find(rows, "implicit-euler", 0.0333333333333);
  ASSERT_TRUE(ie);
  EXPECT_EQ(ie->at("stable"), "1");
  EXPECT_TRUE(std::isfinite(num(*ie, "error_rms")));
  const std::string md = testutil::readFile(out / "study.md");
  EXPECT_NE(md.find("**unstable**"), std::string::npos);
  EXPECT_NE(md.find("simulation became unstable"), std::string::npos);
}

// Emission is seeded and ids are dt-independent, but birth times are spread over the step in
// which a particle falls due: the error of every integrator is first order in dt, and
// particles that are alive in only one run at a frame (deaths at step ends) are not compared.
TEST_F(SceneStudy, EmitterScenesMatchParticlesByIdAndConvergeAtFirstOrder) {
  const fs::path dir = tmp("emitter");
  const std::string scene = testutil::writeFile(dir / "jet.toml", R"([scene]
name = "jet"
duration = 1.0
fps = 30
seed = 4
[solver]
integrator = "symplectic-euler"
dt = 0.004
[[emitter]]
rate = 200.0
spread = 15.0
speed = 4.0
speed_jitter = 0.5
lifetime = 0.5
lifetime_jitter = 0.2
[[force]]
type = "gravity"
)");
  const auto out = dir / "out";
  const auto r = testutil::run("study '" + scene + "' -o '" + out.string() +
                               "' --quiet --integrators symplectic-euler,rk4 "
                               "--dts 0.004,0.002,0.001");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto rows = readCsv(out / "study.csv");
  ASSERT_EQ(rows.size(), 6u);
  for (const char* m : {"symplectic-euler", "rk4"}) {
    const Row* a = find(rows, m, 0.002);
    const Row* b = find(rows, m, 0.001);
    ASSERT_TRUE(a && b) << m;
    EXPECT_NEAR(orderOf(*a, *b), 1.0, 0.35) << m;
    EXPECT_GT(num(*b, "matched"), 0.9) << m;
    EXPECT_LE(num(*b, "matched"), 1.0) << m;
  }
  EXPECT_NE(testutil::readFile(out / "study.md").find("Emitters: ids do not depend on dt"),
            std::string::npos);
}

TEST_F(SceneStudy, VelocityFieldScenesStudyOnlyTheFirstOrderCapableIntegrators) {
  const fs::path dir = tmp("flow");
  const std::string scene = testutil::writeFile(dir / "flow.toml", R"([scene]
name = "flow"
duration = 1.0
fps = 10
[solver]
integrator = "rk4"
dt = 0.02
[[field]]
type = "rotation"
omega = 3.0
[[particle]]
position = [1.0, 0.0, 0.0]
)");
  const auto out = dir / "out";
  const auto r = testutil::run("study '" + scene + "' -o '" + out.string() + "' --quiet");
  ASSERT_EQ(r.status, 0) << r.out;
  std::set<std::string> names;
  for (const auto& row : readCsv(out / "study.csv")) names.insert(row.at("integrator"));
  EXPECT_EQ(names, (std::set<std::string>{"euler", "midpoint", "rk4", "dopri5"}));
  const auto rows = readCsv(out / "study.csv");
  const Row* a = find(rows, "rk4", 0.02);
  const Row* b = find(rows, "rk4", 0.01);
  ASSERT_TRUE(a && b);
  EXPECT_NEAR(orderOf(*a, *b), 4.0, 0.2);
}

TEST_F(SceneStudy, BadFlagsExitTwoNamingTheFlagAndLeaveNoFolder) {
  const fs::path dir = tmp("bad");
  const std::string scene = testutil::writeFile(dir / "osc.toml", kOscillator);
  const std::string flow = testutil::writeFile(dir / "flow.toml", R"([scene]
name = "flow"
[solver]
integrator = "rk4"
[[field]]
type = "uniform"
velocity = [1.0, 0.0, 0.0]
[[particle]]
position = [0.0, 0.0, 0.0]
)");
  const struct {
    std::string args, flag;
  } cases[] = {
      {"'" + scene + "' --integrators euler,leapfrog", "--integrators"},
      {"'" + scene + "' --integrators ''", "--integrators"},
      {"'" + flow + "' --integrators verlet", "--integrators"},
      {"'" + scene + "' --tolerance 0", "--tolerance"},
      {"'" + scene + "' --tolerance -1e-3", "--tolerance"},
      {"'" + scene + "' --dts 0.01,0", "--dts"},
      {"'" + scene + "' --dts 0.01,abc", "--dts"},
      {"'" + scene + "' --duration 0", "--duration"},
      {"'" + (dir / "missing.toml").string() + "'", "missing.toml"},
      {"--integrators rk4", "--integrators"},  // no scene: the reference problems
  };
  for (const auto& c : cases) {
    const auto out = dir / "out";
    const auto r = testutil::run("study " + c.args + " -o '" + out.string() + "' --quiet");
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.flag), std::string::npos) << c.args << "\n" << r.out;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
}

}  // namespace
