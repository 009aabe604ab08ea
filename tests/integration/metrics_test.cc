// Monitoring: live /metrics pages of a learner and an actor pass
// `promtool check metrics` and match docs/metrics.md's table; every metric the
// Grafana dashboard and the alert rules name exists; the Prometheus configs
// pass promtool; a real Prometheus scraping a short training run sees the
// counters grow.
#include <signal.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "gtest/gtest.h"
#include "tests/integration/run_files.h"
#include "tests/test_util.h"

namespace crowdrl::testing {
namespace {

const std::vector<std::string> kQuick = {"--set", "env.human_num=5", "--set", "ppo.epochs=2"};

std::string Trimmed(std::string s) {
  s.erase(s.find_last_not_of("\n ") + 1);
  return s;
}

// name -> type from the "# TYPE" lines of an exposition.
std::map<std::string, std::string> Types(const std::string& page) {
  std::map<std::string, std::string> out;
  for (absl::string_view line : absl::StrSplit(page, '\n')) {
    if (!absl::ConsumePrefix(&line, "# TYPE ")) continue;
    const std::vector<std::string> parts = absl::StrSplit(line, ' ');
    if (parts.size() == 2 && absl::StartsWith(parts[0], "crowdrl_")) out[parts[0]] = parts[1];
  }
  return out;
}

// The metric table of docs/metrics.md: name -> type.
std::map<std::string, std::string> DocumentedTypes() {
  std::map<std::string, std::string> out;
  const std::string readme = ReadFileOrDie(SourcePath("docs/metrics.md"));
  const std::regex row(R"(^\| `(crowdrl_[a-z_]+)` \| (counter|gauge|histogram) \|)");
  for (absl::string_view line : absl::StrSplit(readme, '\n')) {
    std::cmatch m;
    const std::string l(line);
    if (std::regex_search(l.c_str(), m, row)) out[m[1]] = m[2];
  }
  return out;
}

// Metric names used in a dashboard / rules file, histogram suffixes removed.
std::set<std::string> NamesUsedIn(const std::string& path,
                                  const std::map<std::string, std::string>& exported) {
  std::set<std::string> names;
  const std::string text = ReadFileOrDie(path);
  const std::regex name(R"(crowdrl_[a-z_]+)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), name);
       it != std::sregex_iterator(); ++it) {
    std::string n = it->str();
    for (const char* suffix : {"_bucket", "_sum", "_count"}) {
      const std::string base = n.substr(0, n.size() - std::string(suffix).size());
      if (absl::EndsWith(n, suffix) && exported.count(base) &&
          exported.at(base) == "histogram") {
        n = base;
      }
    }
    if (n != "crowdrl_training" && n != "crowdrl_") names.insert(n);
  }
  return names;
}

// The address an actor logged ("metrics on http://HOST:PORT/metrics").
std::string LoggedMetricsAddress(const std::string& log_path) {
  if (!std::filesystem::exists(log_path)) return "";
  const std::string log = ReadFileOrDie(log_path);
  const std::smatch none;
  std::smatch m;
  if (!std::regex_search(log, m, std::regex(R"(metrics on http://([0-9.]+:[0-9]+)/metrics)"))) {
    return "";
  }
  return m[1];
}

double Value(const std::string& page, const std::string& series) {
  for (absl::string_view line : absl::StrSplit(page, '\n')) {
    if (absl::ConsumePrefix(&line, series + " ")) return std::stod(std::string(line));
  }
  return -1;
}

TEST(MetricsTest, LivePagesPassPromtoolAndMatchTheDocsDashboardAndAlerts) {
  const std::string dir = MakeTempDir("metrics_live");
  std::vector<std::string> args = {"learner", "--listen=127.0.0.1:0",
                                   "--metrics_address=127.0.0.1:0", "--run_dir=" + dir,
                                   "--set", "ppo.total_env_steps=100000000"};
  args.insert(args.end(), kQuick.begin(), kQuick.end());
  auto learner = ChildProcess::Start(args, dir + "/learner.log");
  // The metrics server starts before the gRPC server: wait for both files, not just the first.
  ASSERT_TRUE(WaitFor(
      [&] {
        return std::filesystem::exists(dir + "/metrics.address") &&
               std::filesystem::exists(dir + "/learner.address");
      },
      60))
      << ReadFileOrDie(dir + "/learner.log");
  const std::string learner_metrics = Trimmed(ReadFileOrDie(dir + "/metrics.address"));
  const std::string address = Trimmed(ReadFileOrDie(dir + "/learner.address"));
  auto actor = ChildProcess::Start(
      {"actor", "--learner=" + address, "--metrics_address=127.0.0.1:0"}, dir + "/actor.log");
  std::string actor_metrics;
  ASSERT_TRUE(WaitFor(
      [&] { return !(actor_metrics = LoggedMetricsAddress(dir + "/actor.log")).empty(); }, 60))
      << ReadFileOrDie(dir + "/actor.log");
  std::string learner_page, actor_page;
  ASSERT_TRUE(WaitFor(
      [&] {
        learner_page = HttpGet(learner_metrics, "/metrics").value_or("");
        return Value(learner_page, "crowdrl_learner_updates_total") >= 2;
      },
      120))
      << learner_page;
  actor_page = HttpGet(actor_metrics, "/metrics").value_or("");
  EXPECT_GT(Value(actor_page, "crowdrl_actor_env_steps_total"), 0) << actor_page;
  // Both processes multiply matrices somewhere (oneDNN or OpenBLAS) and count it.
  for (const std::string* page : {&learner_page, &actor_page}) {
    double products = 0;
    for (const char* kernel : {"onednn_f32", "onednn_bf16", "openblas"}) {
      products += std::max(0.0, Value(*page, absl::StrCat("crowdrl_matmul_products_total{kernel=\"",
                                                          kernel, "\"}")));
    }
    EXPECT_GT(products, 0) << *page;
    EXPECT_GE(Value(*page, "crowdrl_matmul_fallbacks_total"), 0) << *page;
  }

  for (const std::string* page : {&learner_page, &actor_page}) {
    std::string out;
    EXPECT_EQ(RunProgram({"promtool", "check", "metrics"}, *page, &out), 0) << out;
  }
  std::map<std::string, std::string> exported = Types(learner_page);
  const std::map<std::string, std::string> actor_types = Types(actor_page);
  exported.insert(actor_types.begin(), actor_types.end());
  EXPECT_EQ(exported, DocumentedTypes()) << "docs/metrics.md's table and /metrics differ";
  for (const std::string file :
       {"deploy/grafana/dashboards/crowdrl.json", "deploy/prometheus/alerts.yml"}) {
    const std::set<std::string> used = NamesUsedIn(SourcePath(file), exported);
    EXPECT_GE(used.size(), 5u) << file;
    for (const std::string& name : used) {
      EXPECT_TRUE(exported.count(name)) << file << " uses " << name << ", which no process exports";
    }
  }
  learner->Signal(SIGTERM);
  EXPECT_EQ(learner->Wait(60), std::optional<int>(0));
  actor->Signal(SIGTERM);
  EXPECT_EQ(actor->Wait(30), std::optional<int>(0));
}

TEST(MetricsTest, PrometheusConfigsAndRulesPassPromtool) {
  std::string out;
  EXPECT_EQ(RunProgram({"promtool", "check", "config",
                        SourcePath("deploy/prometheus/prometheus.yml")}, "", &out), 0)
      << out;
  EXPECT_EQ(RunProgram({"promtool", "check", "rules",
                        SourcePath("deploy/prometheus/alerts.yml")}, "", &out), 0)
      << out;
  // Debian's promtool has no Kubernetes service discovery: check the rest of
  // the Kubernetes config with a static target in its place.
  const std::string dir = MakeTempDir("k8s_config");
  std::string k8s = ReadFileOrDie(SourcePath("deploy/prometheus/prometheus-kubernetes.yml"));
  const std::string sd = "    kubernetes_sd_configs:\n      - role: pod\n";
  ASSERT_NE(k8s.find(sd), std::string::npos);
  k8s.replace(k8s.find(sd), sd.size(),
              "    static_configs:\n      - targets: [\"127.0.0.1:9400\"]\n");
  std::ofstream(dir + "/prometheus.yml") << k8s;
  std::filesystem::copy_file(SourcePath("deploy/prometheus/alerts.yml"), dir + "/alerts.yml");
  EXPECT_EQ(RunProgram({"promtool", "check", "config", dir + "/prometheus.yml"}, "", &out), 0)
      << out;
}

// The value of a one-series instant query, or -1.
double Query(const std::string& prometheus, const std::string& query) {
  std::string escaped;
  for (char c : query) {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '_') {
      escaped += c;
    } else {
      escaped += absl::StrCat("%", absl::Hex(static_cast<unsigned char>(c), absl::kZeroPad2));
    }
  }
  const std::optional<std::string> body =
      HttpGet(prometheus, "/api/v1/query?query=" + escaped);
  if (!body.has_value()) return -1;
  const google::protobuf::Value json = ParseJsonOrDie(*body);
  const auto& fields = json.struct_value().fields();
  if (!fields.count("data")) return -1;
  const auto& result = fields.at("data").struct_value().fields().at("result").list_value();
  if (result.values_size() != 1) return -1;
  const auto& value = result.values(0).struct_value().fields().at("value").list_value();
  return std::stod(value.values(1).string_value());
}

TEST(MetricsTest, RealPrometheusSeesTrainingCountersGrow) {
  const std::string dir = MakeTempDir("prometheus");
  const int metrics_port = FreeLoopbackPort();
  const int web_port = FreeLoopbackPort();
  ASSERT_GT(metrics_port, 0);
  ASSERT_NE(metrics_port, web_port);
  std::ofstream(dir + "/prometheus.yml")
      << "global:\n  scrape_interval: 1s\nscrape_configs:\n  - job_name: crowdrl-learner\n"
      << "    static_configs:\n      - targets: [\"127.0.0.1:" << metrics_port << "\"]\n";
  const std::string web = absl::StrCat("127.0.0.1:", web_port);
  auto prometheus = ChildProcess::StartProgram(
      {"prometheus", "--config.file=" + dir + "/prometheus.yml",
       "--storage.tsdb.path=" + dir + "/data", "--web.listen-address=" + web},
      dir + "/prometheus.log");
  ASSERT_TRUE(WaitFor([&] { return HttpGet(web, "/-/ready").has_value(); }, 60))
      << ReadFileOrDie(dir + "/prometheus.log");

  std::vector<std::string> args = {"train", "--actors=2", "--skip_eval",
                                   "--run_dir=" + dir + "/run",
                                   absl::StrCat("--metrics_address=127.0.0.1:", metrics_port),
                                   "--set", "ppo.total_env_steps=96000"};
  args.insert(args.end(), kQuick.begin(), kQuick.end());
  auto train = ChildProcess::Start(args, dir + "/train.log");
  double first = -1;
  ASSERT_TRUE(WaitFor(
      [&] { return (first = Query(web, "crowdrl_learner_updates_total")) > 0; }, 90))
      << ReadFileOrDie(dir + "/train.log");
  const double episodes = Query(web, "sum(crowdrl_learner_episodes_total)");
  EXPECT_TRUE(WaitFor([&] { return Query(web, "crowdrl_learner_updates_total") > first; }, 60));
  EXPECT_TRUE(WaitFor(
      [&] { return Query(web, "sum(crowdrl_learner_episodes_total)") > episodes; }, 60));
  EXPECT_GT(Query(web, "crowdrl_learner_connected_actors"), 0);
  ASSERT_EQ(train->Wait(180), std::optional<int>(0)) << ReadFileOrDie(dir + "/train.log");
  prometheus->Signal(SIGTERM);
  prometheus->Wait(30);
}

}  // namespace
}  // namespace crowdrl::testing
