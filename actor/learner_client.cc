#include "actor/learner_client.h"

#include <chrono>
#include <utility>

#include "absl/strings/str_cat.h"
#include "common/protocol.h"

namespace crowdrl::actor {
namespace {

std::string Describe(const grpc::Status& status) {
  return absl::StrCat(status.error_message(), " (code ", static_cast<int>(status.error_code()),
                      ")");
}

}  // namespace

std::shared_ptr<grpc::Channel> LearnerClient::MakeChannel(const std::string& address,
                                                          const ClientSecurity& security,
                                                          int64_t max_message_bytes) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(static_cast<int>(max_message_bytes));
  args.SetMaxSendMessageSize(static_cast<int>(max_message_bytes));
  args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, kKeepaliveTimeMs);
  args.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, kKeepaliveTimeoutMs);
  args.SetInt(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  security.Apply(&args);
  return grpc::CreateCustomChannel(address, security.credentials, args);
}

LearnerClient::LearnerClient(std::shared_ptr<grpc::Channel> channel,
                             const ClientSecurity* security)
    : stub_(v1::Learner::NewStub(std::move(channel))), security_(security) {}

Registration LearnerClient::Register(const v1::RegisterRequest& request, double timeout_s) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000)));
  security_->Apply(&context);
  Registration r;
  const grpc::Status status = stub_->Register(&context, request, &r.lease);
  switch (status.error_code()) {
    case grpc::StatusCode::OK:
      r.outcome = Registration::kLeased;
      break;
    case grpc::StatusCode::FAILED_PRECONDITION:
      r.outcome = Registration::kTrainingDone;
      r.why = status.error_message();
      break;
    case grpc::StatusCode::UNAUTHENTICATED:
      r.outcome = Registration::kUnauthenticated;
      r.why = absl::StrCat("the learner refused this actor's credentials: ",
                           status.error_message());
      break;
    case grpc::StatusCode::INVALID_ARGUMENT:
      r.outcome = Registration::kRefused;
      r.why = absl::StrCat("the learner refused the registration: ", status.error_message());
      break;
    default:
      r.outcome = Registration::kFailed;
      r.why = absl::StrCat("Register failed: ", Describe(status));
  }
  return r;
}

void LearnerClient::WatchWeights(grpc::ClientContext* context, int slot,
                                 WeightsMailbox* mailbox) {
  security_->Apply(context);
  v1::WatchPolicyRequest request;
  request.set_actor_slot(slot);
  request.set_have_version(-1);
  std::unique_ptr<grpc::ClientReader<v1::PolicyWeights>> reader =
      stub_->WatchPolicy(context, request);
  v1::PolicyWeights message;
  WeightsAssembler assembler;
  std::string protocol_error;
  while (reader->Read(&message)) {
    if (message.training_done()) {
      mailbox->MarkDone();
      continue;
    }
    const absl::StatusOr<bool> complete = assembler.Add(message);
    if (!complete.ok()) {
      protocol_error = std::string(complete.status().message());
      context->TryCancel();
      break;
    }
    if (*complete) mailbox->Publish(assembler.version(), assembler.TakeBytes());
  }
  const grpc::Status status = reader->Finish();
  mailbox->MarkBroken(!protocol_error.empty() ? protocol_error
                                              : absl::StrCat("WatchPolicy ended: ",
                                                             Describe(status)));
}

std::unique_ptr<TrajectoryStream> LearnerClient::OpenTrajectories(grpc::ClientContext* context,
                                                                  int64_t lease_id) {
  security_->Apply(context);
  context->AddMetadata(kLeaseMetadataKey, absl::StrCat(lease_id));
  return stub_->StreamTrajectories(context);
}

}  // namespace crowdrl::actor
