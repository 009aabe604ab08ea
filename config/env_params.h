// The run config as env/'s passive parameter structs (env/params.h), so that
// env/ never sees protobuf. Precondition: the config passed
// ValidateRunConfig (config/config.h); its enums then hold known values.
#ifndef CROWDRL_CONFIG_ENV_PARAMS_H_
#define CROWDRL_CONFIG_ENV_PARAMS_H_

#include "crowdrl/v1/config.pb.h"
#include "env/params.h"

namespace crowdrl {

env::EnvParams ToEnvParams(const v1::EnvConfig& config);
env::RewardParams ToRewardParams(const v1::RewardConfig& config);

}  // namespace crowdrl

#endif  // CROWDRL_CONFIG_ENV_PARAMS_H_
