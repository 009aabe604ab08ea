// The layering of docs/development.md ("Layout and dependencies"), checked on
// every #include line of the source tree: a folder may include only the
// folders and libraries its row allows, so a wrong include fails here rather
// than being noticed in review.
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "tests/test_util.h"

namespace crowdrl::testing {
namespace {

// What the files of one folder (or of some of its files) may include: the
// first path component of a quoted or bracketed include ("env", "absl",
// "torch", ...). Standard and system headers (no slash, or sys/, arpa/,
// netinet/) are always allowed.
struct Rule {
  std::string folder;
  // Files of `folder` whose name starts with one of these (empty: all).
  std::vector<std::string> files;
  std::set<std::string> allowed;
};

const std::set<std::string> kSystem = {"sys", "arpa", "netinet", "linux"};

std::vector<Rule> Rules() {
  const std::set<std::string> proto = {"crowdrl", "google"};  // crowdrl/v1/*.pb.h
  auto with = [](std::set<std::string> a, const std::set<std::string>& b) {
    a.insert(b.begin(), b.end());
    return a;
  };
  const std::set<std::string> env = {"env", "absl", "Eigen"};
  const std::set<std::string> common = with({"common", "absl", "prometheus", "grpcpp", "grpc"},
                                            proto);
  // The run config and its conversion to env's parameters and seed ranges;
  // from common only its header-only status macros.
  const std::set<std::string> config = with({"config", "common", "env", "absl"}, proto);
  const std::set<std::string> policy = with({"policy", "config", "common", "env", "torch",
                                             "ATen", "Eigen"},
                                            with(proto, {"absl"}));
  const std::set<std::string> service = with({"learner", "common", "absl", "grpcpp", "grpc",
                                              "prometheus"},
                                             proto);
  return {
      {"env", {}, env},
      {"common", {}, common},
      {"config", {}, config},
      // oneDNN's C API only where the products are dispatched, Prometheus
      // only for their counters.
      {"policy", {"matmul"}, with({"oneapi"}, policy)},
      {"policy", {"matmul_metrics"}, with({"prometheus"}, policy)},
      {"policy", {}, policy},
      // The torch-free session parts (actor/CMakeLists.txt).
      {"actor",
       {"actor_metrics", "chunk_outbox", "learner_client", "weights_mailbox"},
       with({"actor", "common", "env", "absl", "grpcpp", "grpc", "prometheus"}, proto)},
      {"actor", {}, with({"actor", "grpcpp", "grpc", "prometheus"}, policy)},
      // The torch-free service target (learner/CMakeLists.txt).
      {"learner",
       {"chunk_validation", "hub", "learner_metrics", "best_tracker", "policy_stream",
        "return_scaler", "run_directory", "server", "update_stats"},
       service},
      {"learner", {}, with({"learner", "grpcpp", "grpc", "prometheus"}, policy)},
      // The GST predictor: torch, the env seam, the policy's weight files.
      {"predictor", {}, with({"predictor", "common"}, policy)},
      {"experiments", {}, with({"experiments", "config", "common", "env", "absl", "Eigen"},
                               proto)},
      {"bench", {}, with({"benchmark"}, env)},
  };
}

// The rule for a file: the first that names it, else its folder's general one.
const Rule* RuleFor(const std::vector<Rule>& rules, const std::string& folder,
                    const std::string& file) {
  const Rule* general = nullptr;
  for (const Rule& r : rules) {
    if (r.folder != folder) continue;
    if (r.files.empty()) {
      if (general == nullptr) general = &r;
      continue;
    }
    for (const std::string& prefix : r.files) {
      if (file.rfind(prefix + ".", 0) == 0) return &r;
    }
  }
  return general;
}

struct Include {
  int line;
  std::string target;  // as written between the quotes or brackets
};

std::vector<Include> Includes(const std::filesystem::path& path) {
  static const std::regex kInclude(R"(^\s*#\s*include\s*[<"]([^>"]+)[>"])");
  std::vector<Include> out;
  std::ifstream in(path);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    std::smatch m;
    if (std::regex_search(line, m, kInclude)) out.push_back({n, m[1].str()});
  }
  return out;
}

bool IsSource(const std::filesystem::path& p) {
  const std::string ext = p.extension().string();
  return ext == ".h" || ext == ".cc" || ext == ".in";
}

TEST(IncludeRulesTest, EveryFolderIncludesOnlyWhatItsLayerAllows) {
  const std::vector<Rule> rules = Rules();
  std::vector<std::string> violations;
  int checked = 0;
  for (const std::string folder :
       {"env", "common", "config", "policy", "predictor", "actor", "learner", "experiments",
        "bench"}) {
    for (const auto& entry :
         std::filesystem::recursive_directory_iterator(SourcePath(folder))) {
      if (!entry.is_regular_file() || !IsSource(entry.path())) continue;
      const std::string file = entry.path().filename().string();
      const Rule* rule = RuleFor(rules, folder, file);
      ASSERT_NE(rule, nullptr) << folder;
      for (const Include& inc : Includes(entry.path())) {
        ++checked;
        const size_t slash = inc.target.find('/');
        if (slash == std::string::npos) continue;  // <vector>, <unistd.h>
        const std::string top = inc.target.substr(0, slash);
        if (kSystem.count(top) > 0 || rule->allowed.count(top) > 0) continue;
        violations.push_back(folder + "/" + file + ":" + std::to_string(inc.line) +
                             " includes " + inc.target);
      }
    }
  }
  EXPECT_GT(checked, 300) << "the source tree was not found under " << SourcePath("");
  for (const std::string& v : violations) ADD_FAILURE() << v;
}

// Nothing outside cli/ includes it, and actor/ and learner/ never include
// each other (the rules above; this names the rule that a slip breaks).
TEST(IncludeRulesTest, TheRulesForbidWhatTheyMustForbid) {
  const std::vector<Rule> rules = Rules();
  auto allows = [&rules](const std::string& folder, const std::string& file,
                         const std::string& top) {
    return RuleFor(rules, folder, file)->allowed.count(top) > 0;
  };
  for (const std::string folder :
       {"env", "common", "config", "policy", "predictor", "actor", "learner", "experiments",
        "bench"}) {
    EXPECT_FALSE(allows(folder, "x.cc", "cli")) << folder;
    EXPECT_FALSE(allows(folder, "x.cc", "tests")) << folder;
  }
  EXPECT_FALSE(allows("actor", "x.cc", "learner"));
  EXPECT_FALSE(allows("learner", "x.cc", "actor"));
  for (const char* top : {"torch", "ATen", "google", "crowdrl", "grpcpp", "common", "policy"}) {
    EXPECT_FALSE(allows("env", "x.cc", top)) << top;
  }
  for (const char* top : {"torch", "policy", "env"}) {
    EXPECT_FALSE(allows("learner", "hub.cc", top)) << top;
  }
  for (const char* top : {"torch", "ATen", "policy", "learner"}) {
    EXPECT_FALSE(allows("actor", "chunk_outbox.cc", top)) << top;
  }
  for (const char* top : {"torch", "policy", "learner", "actor"}) {
    EXPECT_FALSE(allows("experiments", "x.cc", top)) << top;
  }
  for (const char* top : {"torch", "env", "config"}) {
    EXPECT_FALSE(allows("common", "x.cc", top)) << top;
  }
  for (const char* top : {"torch", "grpcpp", "grpc", "prometheus", "policy"}) {
    EXPECT_FALSE(allows("config", "x.cc", top)) << top;
  }
}

}  // namespace
}  // namespace crowdrl::testing
