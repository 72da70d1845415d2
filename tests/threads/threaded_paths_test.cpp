// The threaded paths under ThreadSanitizer (the `tsan` preset builds this area alone): batch MLS
// evaluation, assembly of K and M, the consistent-integration correction, Nitsche terms and field
// sampling, each run with several threads and compared with one thread. Results are documented as
// independent of the thread count, so they must agree bitwise; TSan reports any data race.

#include <vector>

#include <gtest/gtest.h>

#include "efg/post/fields.hpp"
#include "efg/problem/elasticity.hpp"

namespace {

constexpr int kThreads = 4;

efg::ElasticityProblem plate(int threads, int consistency, efg::EssentialMethod essential) {
  efg::ElasticityProblem p(efg::Domain2D::rectangle({0, 0}, {4, 2}), efg::Elasticity2D{efg::PlaneStress{10.0, 0.3}, 2.0});
  p.spacing = 0.25;
  p.consistency = consistency;
  p.essential = essential;
  p.assembly.threads = threads;
  p.tractions.push_back({efg::boundary_tag::right, [](const Eigen::Vector2d& x, const Eigen::Vector2d&) {
                           return Eigen::Vector2d(1, 0.5 * x.y());
                         }});
  p.displacements.push_back({efg::boundary_tag::left, [](const Eigen::Vector2d&) { return Eigen::Vector2d(0, 0); }});
  return p;
}

bool same(const efg::SparseMatrix& A, const efg::SparseMatrix& B) {
  return A.rows() == B.rows() && A.nonZeros() == B.nonZeros() && efg::SparseMatrix(A - B).norm() == 0;
}

TEST(Threads, BatchEvaluationMatchesOneThread) {
  efg::ElasticityModel<efg::QuadraticBasis<2>> model(plate(1, 0, efg::EssentialMethod::penalty));
  const auto& points = model.assembler().domain().points;
  const auto one = model.approximant().evaluate_batch(points, 1, 1);
  const auto many = model.approximant().evaluate_batch(points, 1, kThreads);
  EXPECT_EQ(one.offsets, many.offsets);
  EXPECT_EQ(one.nodes, many.nodes);
  EXPECT_EQ(one.values, many.values);
  EXPECT_EQ(one.gradients, many.gradients);
}

TEST(Threads, StiffnessMassAndSolutionMatchOneThread) {
  for (int consistency : {0, 1}) {
    efg::ElasticityModel<efg::LinearBasis<2>> serial(plate(1, consistency, efg::EssentialMethod::penalty));
    efg::ElasticityModel<efg::LinearBasis<2>> threaded(plate(kThreads, consistency, efg::EssentialMethod::penalty));
    EXPECT_TRUE(same(serial.mass(), threaded.mass())) << "consistency " << consistency;
    EXPECT_TRUE(same(serial.stiffness(), threaded.stiffness())) << "consistency " << consistency;
    const efg::ElasticitySolution a = serial.solve(), b = threaded.solve();
    ASSERT_TRUE(a.solved && b.solved) << a.factor.message << b.factor.message;
    EXPECT_EQ((a.U - b.U).norm(), 0.0);
  }
}

TEST(Threads, NitscheTermsMatchOneThread) {
  efg::ElasticityModel<efg::LinearBasis<2>> serial(plate(1, 0, efg::EssentialMethod::nitsche));
  efg::ElasticityModel<efg::LinearBasis<2>> threaded(plate(kThreads, 0, efg::EssentialMethod::nitsche));
  const efg::PenaltyTerms a = serial.essential_terms(), b = threaded.essential_terms();
  EXPECT_TRUE(same(a.K, b.K));
  EXPECT_EQ((a.R - b.R).norm(), 0.0);
}

TEST(Threads, FieldSamplesMatchOneThread) {
  efg::ElasticityModel<efg::LinearBasis<2>> model(plate(1, 0, efg::EssentialMethod::penalty));
  const efg::ElasticitySolution s = model.solve();
  ASSERT_TRUE(s.solved) << s.factor.message;
  const efg::ElasticField<efg::MLSApproximant<efg::LinearBasis<2>>> field(model.approximant(), model.problem().material, s.U);
  const auto& points = model.assembler().domain().points;
  const std::vector<efg::FieldSample> one = field.samples(points, 1), many = field.samples(points, kThreads);
  ASSERT_EQ(one.size(), many.size());
  for (std::size_t k = 0; k < one.size(); ++k) {
    EXPECT_EQ(one[k].displacement, many[k].displacement);
    EXPECT_EQ(one[k].stress, many[k].stress);
  }
}

}  // namespace
