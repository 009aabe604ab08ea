// The flags of the crowdrl binary (defined in flags.cc).
#ifndef CROWDRL_CLI_FLAGS_H_
#define CROWDRL_CLI_FLAGS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/flags/declare.h"

ABSL_DECLARE_FLAG(std::string, config);
ABSL_DECLARE_FLAG(int64_t, parent_pid);
ABSL_DECLARE_FLAG(std::string, reference);
ABSL_DECLARE_FLAG(uint32_t, seed);
ABSL_DECLARE_FLAG(std::vector<std::string>, humans);
ABSL_DECLARE_FLAG(std::string, robot_policy);
ABSL_DECLARE_FLAG(std::string, out);
ABSL_DECLARE_FLAG(std::string, input);
ABSL_DECLARE_FLAG(int32_t, cases);
ABSL_DECLARE_FLAG(bool, profile);
ABSL_DECLARE_FLAG(int64_t, first_seed);
ABSL_DECLARE_FLAG(std::string, protocol);
ABSL_DECLARE_FLAG(int32_t, threads);
ABSL_DECLARE_FLAG(std::string, predictor);
ABSL_DECLARE_FLAG(double, seconds);
ABSL_DECLARE_FLAG(std::string, checkpoint);
ABSL_DECLARE_FLAG(bool, describe_policy);
ABSL_DECLARE_FLAG(std::vector<std::string>, policies);

ABSL_DECLARE_FLAG(int32_t, actors);
ABSL_DECLARE_FLAG(std::string, run_dir);
ABSL_DECLARE_FLAG(bool, resume);
ABSL_DECLARE_FLAG(std::string, listen);
ABSL_DECLARE_FLAG(std::string, learner);
ABSL_DECLARE_FLAG(int32_t, envs);
ABSL_DECLARE_FLAG(int32_t, torch_threads);
ABSL_DECLARE_FLAG(bool, skip_eval);
ABSL_DECLARE_FLAG(bool, eval_untrained);
ABSL_DECLARE_FLAG(std::vector<std::string>, modes);
ABSL_DECLARE_FLAG(int64_t, steps);
ABSL_DECLARE_FLAG(std::string, metrics_address);
ABSL_DECLARE_FLAG(std::string, tls_cert);
ABSL_DECLARE_FLAG(std::string, tls_key);
ABSL_DECLARE_FLAG(std::string, tls_ca);
ABSL_DECLARE_FLAG(std::string, tls_server_name);
ABSL_DECLARE_FLAG(std::string, auth_token_file);

ABSL_DECLARE_FLAG(int32_t, seeds);
ABSL_DECLARE_FLAG(int32_t, parallel);
ABSL_DECLARE_FLAG(int32_t, cell);
ABSL_DECLARE_FLAG(std::vector<std::string>, runs);
ABSL_DECLARE_FLAG(std::string, format);
ABSL_DECLARE_FLAG(int32_t, render_episodes);
ABSL_DECLARE_FLAG(bool, check);
ABSL_DECLARE_FLAG(std::string, episodes_out);
ABSL_DECLARE_FLAG(bool, animate);
ABSL_DECLARE_FLAG(int32_t, step);
ABSL_DECLARE_FLAG(std::vector<std::string>, sigmas);
ABSL_DECLARE_FLAG(int32_t, episodes);
ABSL_DECLARE_FLAG(std::string, model);
ABSL_DECLARE_FLAG(int32_t, history);

#endif  // CROWDRL_CLI_FLAGS_H_
