// Weights reassembly and hand-over (actor/weights_mailbox.h) without a
// network: parts in order make a version, anything else is refused with the
// limits named; the mailbox keeps only the newest version and wakes waiters.
#include "actor/weights_mailbox.h"

#include <atomic>
#include <thread>

#include "common/protocol.h"
#include "gtest/gtest.h"

namespace crowdrl::actor {
namespace {

v1::PolicyWeights Part(int64_t version, int part, int num_parts, const std::string& data) {
  v1::PolicyWeights w;
  w.set_policy_version(version);
  w.set_part(part);
  w.set_num_parts(num_parts);
  w.set_data(data);
  return w;
}

const auto kNever = [] { return false; };
const auto kAny = [](int64_t) { return true; };

TEST(WeightsAssemblerTest, PartsInOrderMakeOneVersion) {
  WeightsAssembler a;
  EXPECT_FALSE(*a.Add(Part(4, 0, 3, "ab")));
  EXPECT_FALSE(*a.Add(Part(4, 1, 3, "cd")));
  EXPECT_TRUE(*a.Add(Part(4, 2, 3, "e")));
  EXPECT_EQ(a.version(), 4);
  EXPECT_EQ(a.TakeBytes(), "abcde");
  // The next version starts over at part 0.
  EXPECT_TRUE(*a.Add(Part(5, 0, 1, "z")));
  EXPECT_EQ(a.TakeBytes(), "z");
}

TEST(WeightsAssemblerTest, OutOfOrderInconsistentOrOversizedPartsAreRefused) {
  {
    WeightsAssembler a;
    ASSERT_TRUE(a.Add(Part(1, 0, 3, "a")).ok());
    EXPECT_FALSE(a.Add(Part(1, 2, 3, "c")).ok()) << "a part skipped";
  }
  {
    WeightsAssembler a;
    ASSERT_TRUE(a.Add(Part(1, 0, 3, "a")).ok());
    EXPECT_FALSE(a.Add(Part(2, 1, 3, "b")).ok()) << "another version mid-way";
  }
  {
    WeightsAssembler a;
    ASSERT_TRUE(a.Add(Part(1, 0, 3, "a")).ok());
    EXPECT_FALSE(a.Add(Part(1, 1, 4, "b")).ok()) << "the part count changed";
  }
  {
    WeightsAssembler a;
    EXPECT_FALSE(a.Add(Part(1, 1, 2, "b")).ok()) << "no part 0 first";
  }
  {
    WeightsAssembler a;
    EXPECT_FALSE(a.Add(Part(1, 0, 0, "")).ok()) << "zero parts";
  }
  {
    WeightsAssembler a;
    const int too_many = static_cast<int>(kMaxWeightsBytes / kWeightsPartBytes) + 1;
    const absl::StatusOr<bool> r = a.Add(Part(1, 0, too_many, "a"));
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("limits"), std::string::npos) << r.status();
  }
  {
    WeightsAssembler a;
    EXPECT_FALSE(a.Add(Part(1, 0, 2, std::string(kWeightsPartBytes + 1, 'x'))).ok());
  }
}

TEST(WeightsMailboxTest, KeepsTheNewestVersionAndHandsItOverOnce) {
  WeightsMailbox box;
  box.Publish(1, "one");
  box.Publish(2, "two");
  std::string bytes;
  EXPECT_EQ(box.TakeIfNewer(-1, &bytes), 2);
  EXPECT_EQ(bytes, "two");
  std::string again = "untouched";
  EXPECT_EQ(box.TakeIfNewer(2, &again), -1);
  EXPECT_EQ(again, "untouched");
}

TEST(WeightsMailboxTest, WaitReportsReadyDoneBrokenTimeoutAndStop) {
  WeightsMailbox box;
  EXPECT_EQ(box.Wait(kAny, absl::Milliseconds(30), kNever), WeightsMailbox::Wake::kTimeout);
  EXPECT_EQ(box.Wait(kAny, absl::Seconds(10), [] { return true; }),
            WeightsMailbox::Wake::kStopped);
  box.Publish(3, "w");
  EXPECT_EQ(box.Wait(kAny, absl::Seconds(1), kNever), WeightsMailbox::Wake::kReady);
  EXPECT_EQ(box.Wait([](int64_t v) { return v > 3; }, absl::Milliseconds(30), kNever),
            WeightsMailbox::Wake::kTimeout);
  box.MarkBroken("the stream ended");
  EXPECT_EQ(box.Wait(kAny, absl::Seconds(1), kNever), WeightsMailbox::Wake::kBroken);
  EXPECT_EQ(box.why(), "the stream ended");
  box.Reset();
  box.MarkDone();
  box.MarkBroken("ended after done");
  EXPECT_EQ(box.Wait(kAny, absl::Seconds(1), kNever), WeightsMailbox::Wake::kDone)
      << "a stream that ends after training_done is not broken";
}

TEST(WeightsMailboxTest, AWaiterSeesAnOutsideConditionChangeItIsPokedAbout) {
  WeightsMailbox box;
  box.Publish(1, "w");
  std::atomic<bool> wanted{false};
  std::thread poker([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    wanted = true;
    box.Poke();
  });
  EXPECT_EQ(box.Wait([&](int64_t) { return wanted.load(); }, absl::Seconds(10), kNever),
            WeightsMailbox::Wake::kReady);
  poker.join();
}

}  // namespace
}  // namespace crowdrl::actor
