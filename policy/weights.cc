#include "policy/weights.h"

#include <map>
#include <sstream>

#include "absl/strings/str_cat.h"

namespace crowdrl::policy {
namespace {

std::string Shape(const torch::Tensor& t) {
  std::string s = "[";
  for (int64_t i = 0; i < t.dim(); ++i) absl::StrAppend(&s, i ? ", " : "", t.size(i));
  return s + "]";
}

}  // namespace

void WriteWeights(torch::serialize::OutputArchive& archive, ActorCritic& net) {
  WriteModuleWeights(archive, *net);
}

absl::Status ReadWeights(const std::string& source, torch::serialize::InputArchive& archive,
                         ActorCritic& net) {
  return ReadModuleWeights(source, archive, *net);
}

void WriteModuleWeights(torch::serialize::OutputArchive& archive, torch::nn::Module& net) {
  c10::List<std::string> names;
  c10::List<at::Tensor> tensors;
  for (const auto& item : net.named_parameters()) {
    names.push_back(item.key());
    tensors.push_back(item.value().detach());
  }
  archive.write("param_names", c10::IValue(names));
  archive.write("params", c10::IValue(tensors));
}

absl::Status ReadModuleWeights(const std::string& source,
                               torch::serialize::InputArchive& archive, torch::nn::Module& net) {
  c10::IValue names_value, tensors_value;
  if (!archive.try_read("param_names", names_value) ||
      !archive.try_read("params", tensors_value) || !names_value.isList() ||
      !tensors_value.isTensorList()) {
    return absl::DataLossError(absl::StrCat(source, " holds no network weights"));
  }
  const c10::List<c10::IValue> names = names_value.toList();
  const c10::List<at::Tensor> tensors = tensors_value.toTensorList();
  std::map<std::string, at::Tensor> stored_by_name;
  for (size_t i = 0; i < names.size() && i < tensors.size(); ++i) {
    if (!names.get(i).isString()) {
      return absl::DataLossError(absl::StrCat(source, ": a parameter name is not a string"));
    }
    stored_by_name[names.get(i).toStringRef()] = tensors.get(i);
  }
  const auto params = net.named_parameters();
  if (stored_by_name.size() != params.size()) {
    return absl::InvalidArgumentError(absl::StrCat(
        source, " holds ", stored_by_name.size(), " parameters, the network has ",
        params.size(), ": it was written by a different network architecture"));
  }
  // Check everything before copying anything.
  for (const auto& item : params) {
    const auto it = stored_by_name.find(item.key());
    if (it == stored_by_name.end()) {
      return absl::InvalidArgumentError(absl::StrCat(
          source, " has no parameter ", item.key(),
          ": it was written by a different network architecture"));
    }
    const at::Tensor& stored = it->second;
    if (!stored.sizes().equals(item.value().sizes()) ||
        stored.scalar_type() != item.value().scalar_type()) {
      return absl::InvalidArgumentError(absl::StrCat(
          source, ": parameter ", item.key(), " has shape ", Shape(stored), ", expected ",
          Shape(item.value()), " (a different network architecture)"));
    }
  }
  torch::NoGradGuard no_grad;
  for (const auto& item : params) item.value().copy_(stored_by_name.at(item.key()));
  return absl::OkStatus();
}

std::string SerializeWeights(ActorCritic& net) {
  torch::serialize::OutputArchive archive;
  WriteWeights(archive, net);
  std::ostringstream out;
  archive.save_to(out);
  return std::move(out).str();
}

absl::Status DeserializeWeights(const std::string& bytes, ActorCritic& net) {
  try {
    std::istringstream in(bytes);
    torch::serialize::InputArchive archive;
    archive.load_from(in);
    return ReadWeights("policy weights", archive, net);
  } catch (const c10::Error& e) {
    return absl::DataLossError(
        absl::StrCat("policy weights are corrupt: ", e.what_without_backtrace()));
  }
}

}  // namespace crowdrl::policy
