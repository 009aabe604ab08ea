// Tests for proto/crowdrl/v1/learner.proto: the service shape and tensor bytes.
#include <cstring>

#include "crowdrl/v1/learner.grpc.pb.h"
#include "crowdrl/v1/learner.pb.h"
#include "gtest/gtest.h"

namespace crowdrl {
namespace {

TEST(LearnerProtoTest, ServiceHasRegisterStreamAndWatch) {
  const auto* service = v1::Learner::service_full_name();
  EXPECT_STREQ(service, "crowdrl.v1.Learner");
  const google::protobuf::ServiceDescriptor* d =
      google::protobuf::DescriptorPool::generated_pool()->FindServiceByName(service);
  ASSERT_NE(d, nullptr);
  const auto* reg = d->FindMethodByName("Register");
  const auto* stream = d->FindMethodByName("StreamTrajectories");
  const auto* watch = d->FindMethodByName("WatchPolicy");
  ASSERT_TRUE(reg && stream && watch);
  EXPECT_FALSE(reg->client_streaming() || reg->server_streaming());
  EXPECT_TRUE(stream->client_streaming() && stream->server_streaming());
  EXPECT_TRUE(!watch->client_streaming() && watch->server_streaming());
}

TEST(LearnerProtoTest, ChunkTensorsRoundTripAsRawBytes) {
  const float values[6] = {0.5f, -1.0f, 2.25f, 15.0f, 0.0f, -0.125f};
  v1::TrajectoryChunk chunk;
  chunk.set_sequence(7);
  v1::Tensor* obs = chunk.mutable_observations();
  obs->set_dtype(v1::Tensor::DTYPE_FLOAT32);
  obs->add_shape(1);
  obs->add_shape(2);
  obs->add_shape(3);
  obs->set_data(std::string(reinterpret_cast<const char*>(values), sizeof(values)));
  v1::TrajectoryChunk parsed;
  ASSERT_TRUE(parsed.ParseFromString(chunk.SerializeAsString()));
  ASSERT_EQ(parsed.observations().data().size(), sizeof(values));
  float back[6];
  std::memcpy(back, parsed.observations().data().data(), sizeof(back));
  for (int i = 0; i < 6; ++i) EXPECT_EQ(back[i], values[i]);
  EXPECT_EQ(parsed.observations().shape_size(), 3);
  EXPECT_EQ(parsed.sequence(), 7);
}

}  // namespace
}  // namespace crowdrl
