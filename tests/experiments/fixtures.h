// Small fixture files for the experiments tests: eval.json and curves.csv
// with chosen numbers, and run directories made of them.
#ifndef CROWDRL_TESTS_EXPERIMENTS_FIXTURES_H_
#define CROWDRL_TESTS_EXPERIMENTS_FIXTURES_H_

#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "common/files.h"
#include "gtest/gtest.h"

namespace crowdrl::testing {

struct FixtureEvalRow {
  int humans = 20;
  double sr = 0.5, nt = 20.0, pl = 22.0, itr = 0.05, sd = 0.4;
};

// eval.json as `crowdrl eval --out` writes it (collision = 1 - SR, timeout 0).
inline std::string FixtureEvalJson(const std::vector<FixtureEvalRow>& rows, int cases = 100) {
  std::string out = absl::StrFormat(
      "{\"robot_policy\": \"checkpoint:x\", \"protocol\": \"crowdrl\", \"cases\": %d, "
      "\"reward_kind\": \"crowdnav\", \"predictor\": \"const_vel\", \"threads\": 1, "
      "\"results\": [",
      cases);
  for (size_t i = 0; i < rows.size(); ++i) {
    const FixtureEvalRow& r = rows[i];
    absl::StrAppend(
        &out, i ? ", " : "",
        absl::StrFormat("{\"humans\": %d, \"density_per_m2\": %.6f, \"episodes\": %d, "
                        "\"success_rate\": %.6f, \"collision_rate\": %.6f, \"timeout_rate\": 0, "
                        "\"navigation_time_s\": %.6f, \"path_length_m\": %.6f, "
                        "\"intrusion_time_ratio\": %.6f, \"social_distance_m\": %.6f, "
                        "\"mean_return\": 1.5, \"wall_time_s\": 2.0}",
                        r.humans, r.humans / 144.0, cases, r.sr, 1 - r.sr, r.nt, r.pl, r.itr,
                        r.sd));
  }
  return out + "]}\n";
}

inline void WriteOrDie(const std::string& path, const std::string& text) {
  const absl::Status s = WriteFileAtomically(path, text);
  ASSERT_TRUE(s.ok()) << s;
}

// A curves.csv with `rows` updates of 480 env steps; the return rises by 1
// per update, success_rate is empty (undefined) in the first row.
inline std::string FixtureCurves(int rows) {
  std::string out =
      "update,policy_version,env_steps,wall_time_s,env_steps_per_s,policy_loss,value_loss,"
      "entropy,approx_kl,clip_fraction,grad_norm,explained_variance,lr,update_seconds,chunks,"
      "mean_policy_lag,episodes,mean_return,success_rate,collision_rate,timeout_rate,"
      "dropped_chunks\n";
  for (int u = 1; u <= rows; ++u) {
    absl::StrAppend(&out, absl::StrFormat("%d,%d,%d,%.1f,1000,-0.01,%.3f,2.8,0.01,0.1,1.0,0.5,"
                                          "0.0003,0.2,2,0,%d,%d,%s,0.5,0,0\n",
                                          u, u, 480 * u, 0.5 * u, 1.0 / u, u == 1 ? 0 : 3,
                                          u, u == 1 ? "" : "0.25"));
  }
  return out;
}

}  // namespace crowdrl::testing

#endif  // CROWDRL_TESTS_EXPERIMENTS_FIXTURES_H_
