// The episode outcomes a chunk carries (v1::EpisodeOutcome::Kind) and their
// one spelling in metrics labels and result files. proto3 keeps enum values
// it does not know, so a kind from the wire is looked up here, never used as
// an index: an unknown one has no label.
#ifndef CROWDRL_COMMON_EPISODE_KINDS_H_
#define CROWDRL_COMMON_EPISODE_KINDS_H_

#include "crowdrl/v1/learner.pb.h"

namespace crowdrl {

inline constexpr v1::EpisodeOutcome::Kind kEpisodeKinds[] = {
    v1::EpisodeOutcome::KIND_REACH_GOAL, v1::EpisodeOutcome::KIND_COLLISION,
    v1::EpisodeOutcome::KIND_TIMEOUT};

// "reach_goal", "collision", "timeout"; null for any other value.
inline const char* EpisodeKindLabel(v1::EpisodeOutcome::Kind kind) {
  switch (kind) {
    case v1::EpisodeOutcome::KIND_REACH_GOAL:
      return "reach_goal";
    case v1::EpisodeOutcome::KIND_COLLISION:
      return "collision";
    case v1::EpisodeOutcome::KIND_TIMEOUT:
      return "timeout";
    default:
      return nullptr;
  }
}

}  // namespace crowdrl

#endif  // CROWDRL_COMMON_EPISODE_KINDS_H_
