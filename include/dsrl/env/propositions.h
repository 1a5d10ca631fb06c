#pragma once
// Propositions IV.1 and IV.2 of the paper checked by exhaustive enumeration on the chain MDP:
// every open-loop action sequence of length T is played under each reward, and the sets of
// deadline-safe and ASAP sequences are compared. Nothing here is asserted; it is computed.

#include <cstdint>
#include <map>
#include <string>

namespace dsrl::env {

struct RewardReturns {
  double asap = 0.0;                   ///< return of an ASAP sequence
  double slowest_deadline_safe = 0.0;  ///< return of a deadline-safe sequence with the latest first reach
};

struct PropositionReport {
  int chain_length = 0;
  int deadline = 0;
  std::int64_t policies_enumerated = 0;
  std::int64_t deadline_safe_count = 0;
  /// Sequences whose first reach is the earliest any sequence achieves (Eq. 13).
  std::int64_t asap_count = 0;
  bool asap_subset_of_deadline_safe = false;
  /// Distinct `ds` returns (to 1e-9) over the deadline-safe sequences: Lemma V.1 says 1.
  std::int64_t ds_returns_distinct_over_deadline_safe = 0;
  std::map<std::string, RewardReturns> returns;  ///< by reward name: pbrs, ds, episodic
};

/// @throws InvalidArgument if chain_length < 1, deadline < 1 or deadline > 24 (2^T sequences).
PropositionReport check_propositions(int chain_length, int deadline);

}  // namespace dsrl::env
