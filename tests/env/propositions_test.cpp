#include "dsrl/env/propositions.h"

#include <gtest/gtest.h>

#include "dsrl/core/error.h"

namespace dsrl::env {
namespace {

// The paper's Fig. 3: chain of length 3 (two states between A and B), deadline 5. By hand: 2^5
// sequences; deadline-safe = at least three "next" among five = C(5,3)+C(5,4)+C(5,5) = 16; ASAP =
// the first three are "next" = 4. PBRS: ASAP 1+1+1+0+10 = 13, slowest (reach at 5) 0+0+1+1+10 = 12.
TEST(Propositions, ChainOfFigureThreeByHand) {
  const PropositionReport r = check_propositions(3, 5);
  EXPECT_EQ(r.policies_enumerated, 32);
  EXPECT_EQ(r.deadline_safe_count, 16);
  EXPECT_EQ(r.asap_count, 4);
  EXPECT_TRUE(r.asap_subset_of_deadline_safe);
  EXPECT_EQ(r.ds_returns_distinct_over_deadline_safe, 1);
  EXPECT_DOUBLE_EQ(r.returns.at("pbrs").asap, 13.0);
  EXPECT_DOUBLE_EQ(r.returns.at("pbrs").slowest_deadline_safe, 12.0);
  EXPECT_DOUBLE_EQ(r.returns.at("ds").asap, 10.0);
  EXPECT_DOUBLE_EQ(r.returns.at("ds").slowest_deadline_safe, 10.0);
  EXPECT_DOUBLE_EQ(r.returns.at("episodic").asap, 10.0);
  EXPECT_DOUBLE_EQ(r.returns.at("episodic").slowest_deadline_safe, 10.0);
}

TEST(Propositions, NoDeadlineSafeSequenceWhenTheChainIsTooLong) {
  const PropositionReport r = check_propositions(6, 4);
  EXPECT_EQ(r.deadline_safe_count, 0);
  EXPECT_EQ(r.asap_count, 0);
  EXPECT_EQ(r.ds_returns_distinct_over_deadline_safe, 0);
}

TEST(Propositions, RejectsBadSizes) {
  EXPECT_THROW(check_propositions(0, 5), InvalidArgument);
  EXPECT_THROW(check_propositions(3, 25), InvalidArgument);
}

}  // namespace
}  // namespace dsrl::env
