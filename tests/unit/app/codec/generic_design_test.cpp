// The generic design path as a control engineer drives it (issue 14): full
// weight matrices in the plant's own coordinates, the gains and Riccati
// solutions out, --reduced-order honoured, an order above n refused, and the
// `reduce` command. Checked against the Riccati equations written out here in
// the plant's coordinates (the design solves them in balanced coordinates, so
// the residual is an independent check of the coordinate changes too).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <complex>

#include "app/codec/design_commands.hpp"
#include "app/codec/model_json.hpp"
#include "rt/core/error.hpp"

namespace amb::codec {
namespace {

using nlohmann::json;

// A stable two-mass plant, 4 states, one input, one output (lightly damped
// modes near 10 and 20 rad/s, coupled).
json plant() {
  return {{"A", {{0, 1, 0, 0}, {-100, -0.2, 10, 0}, {0, 0, 0, 1}, {10, 0, -400, -0.4}}},
          {"B", {{0}, {1}, {0}, {0.5}}},
          {"C", {{1, 0, 0.3, 0}}}};
}

Mat m(const json& j) { return matrix_from_json(j, ""); }

std::string field_of(const std::string& cmd, const json& req) {
  try {
    run_design_command(cmd, req);
  } catch (const ConfigError& e) {
    return e.field();
  }
  return "accepted";
}

// X (plant coordinates) solves A'X + XA - X B R^-1 B' X + Q = 0 and K = R^-1 B' X;
// P solves A P + P A' - P C' Re^-1 C P + Gn Qe Gn' = 0 and L = P C' Re^-1.
// 1e-9 relative to ||Q|| (||Gn Qe Gn'||): the design's SLICOT solution in
// balanced coordinates carries ~1e-12 and the two similarity transforms, with
// condition numbers ~1e2 here, lose at most a few digits more.
TEST(GenericLqg, FullWeightsInPlantCoordinatesSolveTheirRiccatiEquations) {
  const json q = {{10, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 5, 0.5}, {0, 0, 0.5, 1}};
  const json gn = {{0, 0}, {1, 0}, {0, 0}, {0, 1}};
  const json qe = {{3, 0.2}, {0.2, 1}};
  const json req = {{"plant", plant()}, {"q", q}, {"r", {{2}}}, {"re", {{0.01}}}, {"qe", qe}, {"gn", gn},
                    {"include", {"gains", "controllers"}}};
  const auto out = run_design_command("design-lqg", req);
  const auto& g = out.at("design").at("gains").at("plant");
  const Mat A = m(plant().at("A")), B = m(plant().at("B")), C = m(plant().at("C"));
  const Mat Q = m(q), R = Mat::Constant(1, 1, 2.0), Re = Mat::Constant(1, 1, 0.01), G = m(gn), Qe = m(qe);
  const Mat X = m(g.at("X")), K = m(g.at("K")), P = m(g.at("P")), L = m(g.at("L"));
  const Mat care = A.transpose() * X + X * A - X * B * R.inverse() * B.transpose() * X + Q;
  EXPECT_LT(care.norm() / Q.norm(), 1e-9);
  EXPECT_LT((K - R.inverse() * B.transpose() * X).norm() / K.norm(), 1e-9);
  const Mat W = G * Qe * G.transpose();
  const Mat fare = A * P + P * A.transpose() - P * C.transpose() * Re.inverse() * C * P + W;
  EXPECT_LT(fare.norm() / W.norm(), 1e-9);
  EXPECT_LT((L - P * C.transpose() * Re.inverse()).norm() / L.norm(), 1e-9);
  // X and P are the stabilising solutions: A - B K and A - L C are stable.
  EXPECT_LT(Eigen::EigenSolver<Mat>(A - B * K).eigenvalues().real().maxCoeff(), 0.0);
  EXPECT_LT(Eigen::EigenSolver<Mat>(A - L * C).eigenvalues().real().maxCoeff(), 0.0);
  // The continuous full-order loop's poles are those of A - BK and A - LC
  // together (separation), 8 of them; to 1e-7 relative (eigenvalues of an
  // 8x8 non-normal matrix).
  const auto& cl = out.at("design").at("closed_loop_poles_full_continuous");
  ASSERT_EQ(cl.size(), 8u);
  Eigen::VectorXcd sep(8);
  sep << Eigen::EigenSolver<Mat>(A - B * K).eigenvalues(), Eigen::EigenSolver<Mat>(A - L * C).eigenvalues();
  for (const auto& p : cl) {
    const std::complex<double> z(p[0].get<double>(), p[1].get<double>());
    double best = 1e300;
    for (Eigen::Index i = 0; i < sep.size(); ++i) best = std::min(best, std::abs(sep(i) - z));
    EXPECT_LT(best, 1e-7 * std::abs(z)) << z;
  }
  EXPECT_EQ(out.at("design").at("controllers").at("full_continuous").at("A").size(), 4u);
}

// The same weight given as modal blocks or as its plant-coordinate matrix
// gives the same regulator: Q_mod = T' q T with x = T xi, here built the other
// way round from the design's own T (1e-9: one more similarity transform).
TEST(GenericLqg, PlantWeightAndModalBlocksAgree) {
  const json base = {{"plant", plant()}, {"r", {{1}}}, {"re", {{0.1}}}, {"include", {"gains"}}, {"reduced_order", 0}};
  json a = base;
  a["q_mod"] = {{{4, 1}, {1, 2}}, {{1, 0}, {0, 3}}};
  const auto ra = run_design_command("design-lqg", a);
  const Mat Ka = m(ra.at("design").at("gains").at("plant").at("K"));
  // Rebuild q from X's definition: the plant-coordinate K of a must be
  // reproduced by the q that the plant-coordinate CARE with X_a implies.
  const Mat A = m(plant().at("A")), B = m(plant().at("B"));
  const Mat Xa = m(ra.at("design").at("gains").at("plant").at("X"));
  Mat q = -(A.transpose() * Xa + Xa * A - Xa * B * B.transpose() * Xa);
  q = 0.5 * (q + q.transpose());
  json b = base;
  b["q"] = matrix_to_json(q);
  const Mat Kb = m(run_design_command("design-lqg", b).at("design").at("gains").at("plant").at("K"));
  EXPECT_LT((Ka - Kb).norm() / Ka.norm(), 1e-9);
}

TEST(GenericLqg, ReducedOrderIsHonouredAndBoundedByTheOrder) {
  const json req = {{"plant", plant()}, {"q", matrix_to_json(Mat::Identity(4, 4))}, {"r", {{1}}}, {"re", {{0.1}}}};
  EXPECT_EQ(run_design_command("design-lqg", req).at("design").at("reduced_order").get<int>(), 4);  // n <= 6: none
  json two = req;
  two["lqg"] = {{"reduced_order", 2}};  // what --reduced-order sets
  EXPECT_EQ(run_design_command("design-lqg", two).at("design").at("reduced_order").get<int>(), 2);
  json top = req;
  top["reduced_order"] = 3;
  EXPECT_EQ(run_design_command("design-lqg", top).at("design").at("reduced_order").get<int>(), 3);
  json over = req;
  over["reduced_order"] = 5;
  EXPECT_EQ(field_of("design-lqg", over), "/reduced_order");
  json over2 = req;
  over2["lqg"] = {{"reduced_order", 9}};
  EXPECT_EQ(field_of("design-lqg", over2), "/lqg/reduced_order");
  json rotor_key = req;
  rotor_key["lqg"] = {{"q_first", 1.0}};
  EXPECT_EQ(field_of("design-lqg", rotor_key), "/lqg/q_first");
  json both = req;
  both["q_mod"] = {{{1, 0}, {0, 1}}};
  EXPECT_EQ(field_of("design-lqg", both), "/q");
  json none = req;
  none.erase("q");
  EXPECT_EQ(field_of("design-lqg", none), "/q");
  json indefinite = req;
  indefinite["q"] = {{1, 0, 0, 0}, {0, -1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  EXPECT_EQ(field_of("design-lqg", indefinite), "/q");
  json bad_gn = req;
  bad_gn["gn"] = {{1}, {0}};
  EXPECT_EQ(field_of("design-lqg", bad_gn), "/gn");
}

// A plant beyond the design chain's limit is refused at once, the limit named
// (issue 14: 2,000 states ran for more than 15 minutes before).
TEST(GenericLqg, APlantBeyondTheSizeLimitIsRefusedAtOnce) {
  const Eigen::Index n = 2000;
  const Mat A = -Mat::Identity(n, n);
  const json big = {{"A", matrix_to_json(A)}, {"B", matrix_to_json(Mat::Ones(n, 1))}, {"C", matrix_to_json(Mat::Ones(1, n))}};
  try {
    run_design_command("design-lqg", {{"plant", big}, {"q", {{1}}}, {"r", {{1}}}, {"re", {{1}}}});
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/plant");
    EXPECT_NE(std::string(e.detail()).find("at most 500"), std::string::npos) << e.detail();
  }
  EXPECT_EQ(field_of("reduce-system", {{"system", big}, {"order", 6}}), "/system");
}

// reduce: a minimal realisation drops an unobservable state and keeps the
// transfer function; singular perturbation keeps the DC gain; truncation
// keeps D and stays within the 2 sum(discarded hsv) bound.
TEST(Reduce, MinimalTruncationAndSingularPerturbation) {
  // The plant plus a fifth state nobody sees (C's entry 0, not coupled back).
  json sys = plant();
  sys["A"] = {{0, 1, 0, 0, 0}, {-100, -0.2, 10, 0, 0}, {0, 0, 0, 1, 0}, {10, 0, -400, -0.4, 0}, {0, 0, 0, 0, -3}};
  sys["B"] = {{0}, {1}, {0}, {0.5}, {1}};
  sys["C"] = {{1, 0, 0.3, 0, 0}};
  const auto mini = run_design_command("reduce-system", {{"system", sys}, {"method", "minimal"}});
  EXPECT_EQ(mini.at("order").get<int>(), 4);
  EXPECT_EQ(mini.at("original_order").get<int>(), 5);
  EXPECT_LT(mini.at("hinf_error").get<double>(), 1e-9);
  const auto spa = run_design_command("reduce-system", {{"system", plant()}, {"order", 2}});
  const double g0 = mini.at("dc_gain").at("original")[0][0].get<double>();
  EXPECT_NEAR(spa.at("dc_gain").at("reduced")[0][0].get<double>(), g0, 1e-10 * std::abs(g0));
  const auto bt = run_design_command("reduce-system", {{"system", plant()}, {"order", 2}, {"method", "truncation"}});
  EXPECT_LE(bt.at("hinf_error").get<double>(), bt.at("error_bound").get<double>() * (1 + 1e-9));
  EXPECT_GT(bt.at("hinf_error").get<double>(), 0.0);
  EXPECT_EQ(field_of("reduce-system", {{"system", plant()}, {"order", 5}}), "/order");
  EXPECT_EQ(field_of("reduce-system", {{"system", plant()}}), "/order");
  EXPECT_EQ(field_of("reduce-system", {{"order", 2}}), "/system");
}

}  // namespace
}  // namespace amb::codec
