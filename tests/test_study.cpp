// test_study.cpp — `partsim study --quick`: the CSV has a row for every integrator x problem
// x step, the numbers show the expected orders and stability, study.md has a table per
// problem, and (when gnuplot is installed) every plot is a non-blank PNG.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "io/png.h"
#include "solvers/integrator.h"
#include "test_helpers.h"

namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kProblems = {"oscillator",
                                            "damped-spring",
                                            "drag",
                                            "orbit",
                                            "stiff-chain",
                                            "cloth-drape",
                                            "pendulum-lagrange",
                                            "pendulum-projection",
                                            "pendulum-spring-1e4",
                                            "pendulum-spring-1e6",
                                            "bead-lagrange",
                                            "bead-projection",
                                            "double-pendulum",
                                            "arenstorf",
                                            "kepler-e0.9"};

struct Row {
  std::string problem, integrator;
  double dt = 0, tolerance = 0, error = 0;
  bool stable = false;
  double seconds = 0, median = 0, min = 0, max = 0;  // wall time per simulated second
  int timedRuns = 0;
};

double field(const std::string& s) { return s.empty() ? 0.0 : std::stod(s); }

class Study : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One folder per process: CTest runs each test in its own process, in parallel.
    dir_ = new fs::path(testutil::freshDir("study_" + std::to_string(::getpid())));
    result_ =
        new testutil::CliResult(testutil::run("study --quick -o '" + dir_->string() + "' --quiet"));
    std::istringstream in(testutil::readFile(*dir_ / "study.csv"));
    std::string line;
    std::getline(in, line);
    header_ = new std::string(line);
    rows_ = new std::vector<Row>;
    while (std::getline(in, line)) {
      std::vector<std::string> f;
      std::stringstream ls(line);
      std::string c;
      while (std::getline(ls, c, ',')) f.push_back(c);
      if (f.size() != 13) continue;
      rows_->push_back({f[0], f[1], field(f[2]), field(f[3]), field(f[4]), f[8] == "1", field(f[5]),
                        field(f[9]), field(f[10]), field(f[11]), static_cast<int>(field(f[12]))});
    }
  }
  static const Row* find(const std::string& p, const std::string& m, double dt) {
    for (const auto& r : *rows_)
      if (r.problem == p && r.integrator == m && std::abs(r.dt - dt) < 1e-12) return &r;
    return nullptr;
  }
  static std::vector<double> dts(const std::string& p, const std::string& m) {
    std::set<double> s;
    for (const auto& r : *rows_)
      if (r.problem == p && r.integrator == m) s.insert(r.dt);
    return {s.begin(), s.end()};
  }
  static fs::path* dir_;
  static testutil::CliResult* result_;
  static std::string* header_;
  static std::vector<Row>* rows_;
};
fs::path* Study::dir_ = nullptr;
testutil::CliResult* Study::result_ = nullptr;
std::string* Study::header_ = nullptr;
std::vector<Row>* Study::rows_ = nullptr;

TEST_F(Study, ExitsZeroAndWritesARowForEveryIntegratorProblemAndStep) {
  ASSERT_EQ(result_->status, 0) << result_->out;
  // The original nine columns first (scripts that read them by position keep working).
  EXPECT_EQ(*header_,
            "problem,integrator,dt,tolerance,error,seconds_per_sim_second,deriv_evals,"
            "cg_iterations,stable,seconds_per_sim_second_median,seconds_per_sim_second_min,"
            "seconds_per_sim_second_max,timed_runs");
  for (const auto& p : kProblems)
    for (const auto& m : partsim::integratorNames()) {
      std::set<double> steps;
      for (const auto& r : *rows_)
        if (r.problem == p && r.integrator == m) steps.insert(m == "dopri5" ? r.tolerance : r.dt);
      EXPECT_EQ(steps.size(), 3u) << p << " " << m;  // --quick: 3 steps (dopri5: tolerances)
    }
  EXPECT_EQ(rows_->size(), kProblems.size() * partsim::integratorNames().size() * 3);
}

// Every run, also under --quick, is timed 5 times: the median is the cost column, between the
// fastest and the slowest run.
TEST_F(Study, EveryTimingIsTheMedianOfFiveRunsBetweenTheirMinAndMax) {
  ASSERT_FALSE(rows_->empty());
  for (const auto& r : *rows_) {
    EXPECT_EQ(r.timedRuns, 5) << r.problem << " " << r.integrator;
    EXPECT_EQ(r.seconds, r.median);
    EXPECT_LE(r.min, r.median);
    EXPECT_LE(r.median, r.max);
    if (r.stable) {
      EXPECT_GT(r.min, 0.0) << r.problem << " " << r.integrator;
    }
  }
}

TEST_F(Study, Rk4BeatsEulerByOrdersOfMagnitudeAndEulerIsFirstOrder) {
  const auto d = dts("oscillator", "euler");
  ASSERT_GE(d.size(), 2u);
  const Row* e1 = find("oscillator", "euler", d[0]);
  const Row* e2 = find("oscillator", "euler", d[1]);  // twice d[0]
  const Row* r1 = find("oscillator", "rk4", d[0]);
  ASSERT_TRUE(e1 && e2 && r1);
  ASSERT_TRUE(e1->stable && e2->stable && r1->stable);
  EXPECT_LT(r1->error * 1e3, e1->error);
  const double order = std::log2(e2->error / e1->error);
  EXPECT_NEAR(order, 1.0, 0.25) << e2->error << " -> " << e1->error;
}

TEST_F(Study, EulerBlowsUpOnTheStiffChainWhereImplicitEulerIsStable) {
  const auto d = dts("stiff-chain", "euler");
  ASSERT_FALSE(d.empty());
  const Row* e = find("stiff-chain", "euler", d.back());
  const Row* ie = find("stiff-chain", "implicit-euler", d.back());
  ASSERT_TRUE(e && ie);
  EXPECT_FALSE(e->stable);
  EXPECT_TRUE(ie->stable);
  EXPECT_TRUE(std::isfinite(ie->error));
}

// The cloth drape is measured against rk4 at a fine step; that reference is checked by rk4 at
// twice its step, and the two must agree far better than any error the study reports.
TEST_F(Study, ClothDrapeReferenceIsConvergedAndExplicitEulerIsUnstableAtTheLargeStep) {
  std::istringstream in(testutil::readFile(*dir_ / "reference.csv"));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "problem,reference,dt,check_dt,check_difference");
  double check = -1, dt = 0, checkDt = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) f.push_back(c);
    if (f.size() == 5 && f[0] == "cloth-drape") {
      EXPECT_EQ(f[1], "rk4");
      dt = std::stod(f[2]);
      checkDt = std::stod(f[3]);
      check = std::stod(f[4]);
    }
  }
  ASSERT_GE(check, 0.0) << "no cloth-drape row in reference.csv";
  EXPECT_DOUBLE_EQ(checkDt, 2 * dt);
  double smallest = INFINITY;
  for (const auto& r : *rows_)
    if (r.problem == "cloth-drape" && r.stable) smallest = std::min(smallest, r.error);
  ASSERT_TRUE(std::isfinite(smallest));
  EXPECT_LT(check, 1e-2 * smallest) << "reference check " << check << " vs smallest " << smallest;

  // Explicit Euler blows up at the largest quick step where implicit Euler is stable; rk4
  // converges at 4th order and symplectic Euler at 1st.
  const auto d = dts("cloth-drape", "euler");
  ASSERT_EQ(d.size(), 3u);
  const Row* e = find("cloth-drape", "euler", d.back());
  const Row* ie = find("cloth-drape", "implicit-euler", d.back());
  ASSERT_TRUE(e && ie);
  EXPECT_FALSE(e->stable);
  EXPECT_TRUE(ie->stable);
  for (const auto& [m, p] : {std::pair{"rk4", 4.0}, std::pair{"symplectic-euler", 1.0}}) {
    const Row* a = find("cloth-drape", m, d[1]);  // twice d[0]
    const Row* b = find("cloth-drape", m, d[0]);
    ASSERT_TRUE(a && b && a->stable && b->stable) << m;
    EXPECT_NEAR(std::log2(a->error / b->error), p, 0.2) << m;
  }
}

TEST_F(Study, MarkdownHasATablePerProblem) {
  const std::string md = testutil::readFile(*dir_ / "study.md");
  for (const auto& p : kProblems) {
    const auto at = md.find("## " + p + "\n");
    ASSERT_NE(at, std::string::npos) << p;
    EXPECT_NE(md.find("| integrator |", at), std::string::npos) << p;
  }
}

TEST_F(Study, DrawsANonBlankPlotPerProblemWhenGnuplotIsInstalled) {
  if (::access("/usr/bin/gnuplot", X_OK) != 0) GTEST_SKIP() << "gnuplot is not installed";
  for (const auto& p : kProblems) {
    const auto path = *dir_ / (p + ".png");
    ASSERT_TRUE(fs::exists(path)) << path;
    const partsim::Image img = partsim::readPng(path.string());
    ASSERT_GT(img.width, 100);
    ASSERT_GT(img.height, 100);
    std::set<std::uint32_t> colours;
    for (std::size_t i = 0; i + 3 < img.rgba.size(); i += 4)
      colours.insert(static_cast<std::uint32_t>(img.rgba[i]) << 16 |
                     static_cast<std::uint32_t>(img.rgba[i + 1]) << 8 | img.rgba[i + 2]);
    EXPECT_GT(colours.size(), 4u) << path << " looks blank";
  }
  for (const auto& e : fs::directory_iterator(*dir_))
    EXPECT_EQ(e.path().extension().string().find("tmp"), std::string::npos) << e.path();
}

}  // namespace
