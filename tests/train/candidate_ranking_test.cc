// SummarizeRanking against hand-made decisions: a critic that orders the candidates as their
// returns scores Spearman 1 and picks the best; a reversed one -1 and the worst.

#include "train/candidate_ranking.h"

#include <gtest/gtest.h>

#include <vector>

namespace spirl::train {
namespace {

RankedDecision Decision(std::vector<double> q, std::vector<double> soft) {
  RankedDecision d;
  for (size_t i = 0; i < q.size(); ++i) {
    RankedCandidate c;
    c.q_min = q[i];
    c.soft_return = soft[i];
    c.soft_return_std = 2.0;
    d.candidates.push_back(c);
  }
  return d;
}

TEST(CandidateRankingTest, ACriticThatOrdersTheCandidatesAsTheirReturnsPicksTheBest) {
  const std::vector<RankedDecision> ranked = {Decision({1, 2, 3, 4}, {10, 20, 30, 60})};
  const CandidateRankingSummary s = SummarizeRanking(ranked, 4);
  EXPECT_EQ(s.decisions, 1);
  EXPECT_DOUBLE_EQ(s.spearman, 1.0);
  EXPECT_DOUBLE_EQ(s.argmax_q_best, 1.0);
  EXPECT_DOUBLE_EQ(s.gain_available, 60 - 30);  // best minus the mean of 10, 20, 30, 60
  EXPECT_DOUBLE_EQ(s.gain_by_q, s.gain_available);
  EXPECT_DOUBLE_EQ(s.q_minus_soft, (1 + 2 + 3 + 4 - 120) / 4.0);
  EXPECT_DOUBLE_EQ(s.rollout_noise, 2.0 / 2.0);  // std 2 over sqrt(4) rollouts
}

TEST(CandidateRankingTest, AReversedCriticScoresMinusOneAndPicksTheWorst) {
  const std::vector<RankedDecision> ranked = {Decision({4, 3, 2, 1}, {10, 20, 30, 60}),
                                              Decision({5, 5, 1}, {1, 1, 7})};
  const CandidateRankingSummary s = SummarizeRanking(ranked, 1);
  EXPECT_EQ(s.decisions, 2);
  // The second decision's tied Q (5, 5, 1) against returns (1, 1, 7): ranks (1.5, 1.5, 0)
  // and (0.5, 0.5, 2), correlation -1.
  EXPECT_NEAR(s.spearman, -1.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.argmax_q_best, 0.0);
  EXPECT_DOUBLE_EQ(s.gain_by_q, ((10 - 30) + (1 - 3)) / 2.0);
}

TEST(CandidateRankingTest, BadOptionsAreRefusedNamingThem) {
  CandidateRankingOptions options;
  options.candidates = 1;
  const Status s = RankCandidates("/nonexistent", "", options).status();
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("candidates >= 2"), std::string::npos) << s.ToString();
}

}  // namespace
}  // namespace spirl::train
