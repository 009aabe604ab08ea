// Offline validation of the deploy files (no Docker engine or cluster here):
// kustomize renders every overlay and the grid job; every crowdrl flag the
// files pass exists (`crowdrl --helpfull`) and belongs to its command
// (`crowdrl <command> --help`); images, ports, service names and config paths
// agree across the Dockerfile, compose and the manifests; the run configs
// load; the compose Prometheus config passes promtool; the runtime image
// installs every library the binary links.
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "gtest/gtest.h"
#include "tests/test_util.h"

namespace crowdrl::testing {
namespace {

namespace fs = std::filesystem;

std::string Kustomize(const std::string& dir) {
  std::string out;
  const int rc = RunProgram({"kubectl", "kustomize", SourcePath(dir)}, "", &out, 60);
  EXPECT_EQ(rc, 0) << "kubectl kustomize " << dir << ":\n" << out;
  return out;
}

// The documents of a rendered multi-document YAML.
std::vector<std::string> Documents(const std::string& yaml) {
  std::vector<std::string> docs;
  for (absl::string_view d : absl::StrSplit(yaml, "\n---\n")) docs.emplace_back(d);
  return docs;
}

std::string KindOf(const std::string& doc) {
  std::smatch m;
  static const std::regex kind("(^|\n)kind: (\\w+)");
  return std::regex_search(doc, m, kind) ? m[2].str() : "";
}

std::string DocumentOfKind(const std::string& yaml, const std::string& kind) {
  for (const std::string& d : Documents(yaml)) {
    if (KindOf(d) == kind) return d;
  }
  ADD_FAILURE() << "no " << kind << " in\n" << yaml;
  return "";
}

// The YAML list items under the first "args:" (or "command:") key of a
// document or block: "- value" lines more indented than the key.
std::vector<std::string> ListUnder(const std::string& text, const std::string& key) {
  std::vector<std::string> items;
  bool in = false;
  size_t indent = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    const size_t lead = line.find_first_not_of(' ');
    if (lead == absl::string_view::npos) continue;
    const absl::string_view body = line.substr(lead);
    if (!in) {
      // "args:" or, in rendered manifests, "- args:" opening a list item.
      if (body == key + ":") {
        in = true;
        indent = lead;
      } else if (body == "- " + key + ":") {
        in = true;
        indent = lead + 2;
      }
      continue;
    }
    if (lead < indent || (lead == indent && !absl::StartsWith(body, "- "))) break;
    if (absl::StartsWith(body, "- ")) {
      std::string item(absl::StripAsciiWhitespace(body.substr(2)));
      if (item.size() >= 2 && item.front() == '"' && item.back() == '"') {
        item = item.substr(1, item.size() - 2);
      }
      items.push_back(item);
    }
  }
  return items;
}

// "--name=value" -> name; "--name" -> name.
std::string FlagName(const std::string& arg) {
  return arg.substr(2, arg.find('=') == std::string::npos ? std::string::npos : arg.find('=') - 2);
}
std::string FlagValue(const std::vector<std::string>& args, const std::string& name) {
  for (const std::string& a : args) {
    if (absl::StartsWith(a, "--" + name + "=")) return a.substr(name.size() + 3);
  }
  return "";
}

// The flags crowdrl's help lists: all (--helpfull) or one command's.
std::set<std::string> HelpFlags(const std::vector<std::string>& args) {
  const CommandResult help = RunCrowdrl(args);
  std::set<std::string> flags;
  const std::string text = help.out + help.err;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    absl::string_view body = absl::StripLeadingAsciiWhitespace(line);
    if (body.size() == line.size() || !absl::ConsumePrefix(&body, absl::string_view("--"))) {
      continue;
    }
    const size_t end = body.find_first_not_of("abcdefghijklmnopqrstuvwxyz_");
    flags.insert(std::string(body.substr(0, end)));
  }
  EXPECT_FALSE(flags.empty()) << absl::StrJoin(args, " ") << ":\n" << text;
  return flags;
}

// One crowdrl invocation found in a deploy file.
struct Invocation {
  std::string where;
  std::vector<std::string> args;  // subcommand words first
};

void CheckFlags(const Invocation& inv) {
  SCOPED_TRACE(inv.where + ": " + absl::StrJoin(inv.args, " "));
  static const std::set<std::string> all = HelpFlags({"--helpfull"});
  std::vector<std::string> command;
  for (const std::string& a : inv.args) {
    if (absl::StartsWith(a, "--")) break;
    command.push_back(a);
  }
  ASSERT_FALSE(command.empty());
  std::vector<std::string> help_args = command;
  help_args.push_back("--help");
  const CommandResult help = RunCrowdrl(help_args);
  ASSERT_EQ(help.exit_code, 0) << "crowdrl " << absl::StrJoin(command, " ") << " is no command";
  const std::set<std::string> own = HelpFlags(help_args);
  for (const std::string& a : inv.args) {
    if (!absl::StartsWith(a, "--")) continue;
    const std::string name = FlagName(a);
    if (name == "set" || name == "param") {
      EXPECT_TRUE(own.count(name) || help.out.find("--" + name) != std::string::npos) << name;
      continue;
    }
    EXPECT_TRUE(all.count(name)) << "--" << name << " is not a crowdrl flag";
    EXPECT_TRUE(own.count(name)) << "--" << name << " is not a flag of crowdrl "
                                 << absl::StrJoin(command, " ");
  }
}

// The compose services that run the crowdrl image, with their command lists.
std::map<std::string, std::string> ComposeServices(const std::string& compose) {
  std::map<std::string, std::string> blocks;
  std::string current;
  bool in_services = false;
  for (absl::string_view line : absl::StrSplit(compose, '\n')) {
    if (line == "services:") {
      in_services = true;
      continue;
    }
    if (!line.empty() && line[0] != ' ' && line[0] != '#') in_services = false;
    if (!in_services) continue;
    if (line.size() > 3 && line.substr(0, 2) == "  " && line[2] != ' ' && line.back() == ':') {
      current = std::string(line.substr(2, line.size() - 3));
      continue;
    }
    if (!current.empty()) absl::StrAppend(&blocks[current], line, "\n");
  }
  return blocks;
}

TEST(DeployFilesTest, KustomizeRendersEveryOverlayAndTheGridJob) {
  const std::string small = Kustomize("deploy/k8s/overlays/small");
  const std::string large = Kustomize("deploy/k8s/overlays/large");
  const std::string secure = Kustomize("deploy/k8s/overlays/secure");
  for (const std::string* y : {&small, &large, &secure}) {
    std::multiset<std::string> kinds;
    for (const std::string& d : Documents(*y)) kinds.insert(KindOf(d));
    EXPECT_EQ(kinds, (std::multiset<std::string>{"ConfigMap", "Deployment", "Service",
                                                 "StatefulSet"}));
  }
  EXPECT_NE(DocumentOfKind(small, "Deployment").find("replicas: 2\n"), std::string::npos);
  EXPECT_NE(DocumentOfKind(large, "Deployment").find("replicas: 16\n"), std::string::npos);
  EXPECT_NE(large.find("--torch_threads=8"), std::string::npos);
  EXPECT_NE(large.find("namespace: crowdrl-large"), std::string::npos);
  // The learner's config comes from the generated ConfigMap it mounts.
  const std::string cm = DocumentOfKind(small, "ConfigMap");
  std::smatch name;
  ASSERT_TRUE(std::regex_search(cm, name, std::regex("name: (crowdrl-run-config-\\w+)")));
  EXPECT_NE(DocumentOfKind(small, "StatefulSet").find("name: " + name[1].str()),
            std::string::npos);

  const std::string grid = Kustomize("deploy/k8s/grid");
  const std::string job = DocumentOfKind(grid, "Job");
  EXPECT_NE(job.find("completionMode: Indexed"), std::string::npos);
  EXPECT_NE(job.find("batch.kubernetes.io/job-completion-index"), std::string::npos);
  // completions = the number of cells the job's own arguments describe.
  const std::vector<std::string> args = ListUnder(job, "args");
  int cells = 1;
  for (const std::string& a : args) {
    if (absl::StartsWith(a, "--param=")) {
      cells *= static_cast<int>(std::count(a.begin(), a.end(), ',')) + 1;
    }
  }
  int seeds = 1;
  ASSERT_TRUE(absl::SimpleAtoi(FlagValue(args, "seeds"), &seeds));
  EXPECT_NE(job.find(absl::StrCat("completions: ", cells * seeds, "\n")), std::string::npos)
      << cells << " x " << seeds << "\n" << job;
  EXPECT_EQ(FlagValue(args, "cell"), "$(CELL)");
}

TEST(DeployFilesTest, SecureOverlayMountsTheSecretAndProbesOverTcp) {
  const std::string secure = Kustomize("deploy/k8s/overlays/secure");
  const std::string sts = DocumentOfKind(secure, "StatefulSet");
  const std::string actors = DocumentOfKind(secure, "Deployment");
  const std::vector<std::string> learner_args = ListUnder(sts, "args");
  const std::vector<std::string> actor_args = ListUnder(actors, "args");
  // Every credential flag points into the mounted Secret, whose file names
  // are those scripts/make_certs.sh writes.
  const std::string dir = "/etc/crowdrl-tls/";
  EXPECT_EQ(FlagValue(learner_args, "tls_cert"), dir + "learner.pem");
  EXPECT_EQ(FlagValue(learner_args, "tls_key"), dir + "learner.key");
  EXPECT_EQ(FlagValue(learner_args, "tls_ca"), dir + "ca.pem");
  EXPECT_EQ(FlagValue(learner_args, "auth_token_file"), dir + "token");
  EXPECT_EQ(FlagValue(actor_args, "tls_ca"), dir + "ca.pem");
  EXPECT_EQ(FlagValue(actor_args, "tls_cert"), dir + "actor.pem");
  EXPECT_EQ(FlagValue(actor_args, "tls_key"), dir + "actor.key");
  EXPECT_EQ(FlagValue(actor_args, "auth_token_file"), dir + "token");
  // The base's other arguments survive the patch.
  EXPECT_EQ(FlagValue(learner_args, "listen"), "0.0.0.0:50051");
  EXPECT_EQ(FlagValue(actor_args, "learner"), "crowdrl-learner:50051");
  const std::string script = ReadFileOrDie(SourcePath("scripts/make_certs.sh"));
  for (const char* file : {"ca.pem", "learner.pem", "learner.key", "actor.pem", "actor.key"}) {
    EXPECT_NE(script.find(file), std::string::npos) << file;
  }
  for (const std::string* d : {&sts, &actors}) {
    EXPECT_NE(d->find("mountPath: /etc/crowdrl-tls"), std::string::npos);
    EXPECT_NE(d->find("secretName: crowdrl-tls"), std::string::npos);
    EXPECT_NE(d->find("fsGroup: 10001"), std::string::npos);
  }
  // Kubernetes' gRPC probe cannot speak TLS: TCP probes instead.
  EXPECT_EQ(sts.find("grpc:"), std::string::npos) << sts;
  EXPECT_NE(sts.find("tcpSocket:"), std::string::npos);
}

TEST(DeployFilesTest, EveryCrowdrlFlagExistsAndBelongsToItsCommand) {
  std::vector<Invocation> all;
  for (const char* dir : {"deploy/k8s/overlays/small", "deploy/k8s/overlays/large",
                          "deploy/k8s/overlays/secure", "deploy/k8s/grid"}) {
    for (const std::string& d : Documents(Kustomize(dir))) {
      if (d.find("image: crowdrl:") == std::string::npos) continue;
      all.push_back({std::string(dir) + " " + KindOf(d), ListUnder(d, "args")});
    }
  }
  const std::string compose = ReadFileOrDie(SourcePath("deploy/compose/compose.yaml"));
  for (const auto& [service, block] : ComposeServices(compose)) {
    if (block.find("<<: *image") == std::string::npos) continue;
    all.push_back({"compose " + service, ListUnder(block, "command")});
  }
  ASSERT_EQ(all.size(), 3u * 2u + 1u + 2u);  // learner, actor x 3 overlays; grid; compose x 2
  for (const Invocation& inv : all) CheckFlags(inv);
}

TEST(DeployFilesTest, ImagesPortsNamesAndConfigsAgree) {
  const std::string dockerfile = ReadFileOrDie(SourcePath("deploy/docker/Dockerfile"));
  EXPECT_NE(dockerfile.find("EXPOSE 50051 9400 9401"), std::string::npos);
  EXPECT_NE(dockerfile.find("ENTRYPOINT [\"crowdrl\"]"), std::string::npos);
  EXPECT_NE(dockerfile.find("-t crowdrl:latest"), std::string::npos);
  EXPECT_NE(dockerfile.find("COPY configs/ /etc/crowdrl/configs/"), std::string::npos);
  std::smatch user;
  ASSERT_TRUE(std::regex_search(dockerfile, user, std::regex("\nUSER (\\d+)")));
  EXPECT_NE(user[1].str(), "0");

  const std::string small = Kustomize("deploy/k8s/overlays/small");
  const std::string sts = DocumentOfKind(small, "StatefulSet");
  const std::string svc = DocumentOfKind(small, "Service");
  const std::string actors = DocumentOfKind(small, "Deployment");
  const std::vector<std::string> learner_args = ListUnder(sts, "args");
  const std::vector<std::string> actor_args = ListUnder(actors, "args");
  EXPECT_EQ(FlagValue(learner_args, "listen"), "0.0.0.0:50051");
  EXPECT_EQ(FlagValue(learner_args, "metrics_address"), "0.0.0.0:9400");
  EXPECT_EQ(FlagValue(actor_args, "metrics_address"), "0.0.0.0:9401");
  for (const char* want : {"containerPort: 50051", "containerPort: 9400", "port: 50051",
                           "service: crowdrl.v1.Learner", "prometheus.io/port: \"9400\"",
                           "image: crowdrl:latest", "runAsNonRoot: true"}) {
    EXPECT_NE(sts.find(want), std::string::npos) << want;
  }
  for (const char* want : {"containerPort: 9401", "prometheus.io/port: \"9401\"",
                           "image: crowdrl:latest"}) {
    EXPECT_NE(actors.find(want), std::string::npos) << want;
  }
  // The actors reach the learner through the Service, by its name and port.
  std::smatch svc_name;
  ASSERT_TRUE(std::regex_search(svc, svc_name, std::regex("\n  name: ([\\w-]+)")));
  EXPECT_EQ(FlagValue(actor_args, "learner"), svc_name[1].str() + ":50051");
  EXPECT_NE(svc.find("port: 50051"), std::string::npos);
  EXPECT_NE(sts.find("serviceName: " + svc_name[1].str()), std::string::npos);
  EXPECT_EQ(FlagValue(learner_args, "config"), "/etc/crowdrl/run.textproto");
  EXPECT_NE(sts.find("mountPath: /etc/crowdrl\n"), std::string::npos);

  const std::string compose = ReadFileOrDie(SourcePath("deploy/compose/compose.yaml"));
  const auto services = ComposeServices(compose);
  ASSERT_TRUE(services.count("learner") && services.count("actor"));
  EXPECT_NE(compose.find("image: crowdrl:latest"), std::string::npos);
  const std::vector<std::string> c_learner = ListUnder(services.at("learner"), "command");
  const std::vector<std::string> c_actor = ListUnder(services.at("actor"), "command");
  EXPECT_EQ(FlagValue(c_learner, "listen"), "0.0.0.0:50051");
  EXPECT_EQ(FlagValue(c_learner, "metrics_address"), "0.0.0.0:9400");
  EXPECT_EQ(FlagValue(c_actor, "learner"), "learner:50051");
  EXPECT_EQ(FlagValue(c_actor, "metrics_address"), "0.0.0.0:9401");
  EXPECT_EQ(FlagValue(c_learner, "config"), "/etc/crowdrl/run.textproto");
  EXPECT_NE(services.at("learner").find("./run.textproto:/etc/crowdrl/run.textproto"),
            std::string::npos);
  EXPECT_NE(services.at("learner").find("dockerfile: deploy/docker/Dockerfile"),
            std::string::npos);
  const std::string prom = ReadFileOrDie(SourcePath("deploy/compose/prometheus.yml"));
  EXPECT_NE(prom.find("\"learner:9400\""), std::string::npos);
  EXPECT_NE(prom.find("names: [\"actor\"]"), std::string::npos);
  EXPECT_NE(prom.find("port: 9401"), std::string::npos);

  // Paths into the image's configs/ exist in the repository.
  const std::string grid_job = DocumentOfKind(Kustomize("deploy/k8s/grid"), "Job");
  const std::string config = FlagValue(ListUnder(grid_job, "args"), "config");
  ASSERT_TRUE(absl::StartsWith(config, "/etc/crowdrl/configs/")) << config;
  EXPECT_TRUE(fs::exists(SourcePath("configs/" + config.substr(21)))) << config;
}

TEST(DeployFilesTest, RunConfigsLoadAndComposePrometheusPassesPromtool) {
  for (const char* f : {"deploy/compose/run.textproto", "deploy/k8s/base/run.textproto",
                        "deploy/k8s/overlays/large/run.textproto"}) {
    const CommandResult r = RunCrowdrl({"config", "--config=" + SourcePath(f)});
    EXPECT_EQ(r.exit_code, 0) << f << ": " << r.err;
  }
  // promtool resolves rule files beside the config: lay them out as mounted.
  const std::string dir = MakeTempDir("compose_prometheus");
  fs::copy_file(SourcePath("deploy/compose/prometheus.yml"), dir + "/prometheus.yml");
  fs::copy_file(SourcePath("deploy/prometheus/alerts.yml"), dir + "/alerts.yml");
  std::string out;
  EXPECT_EQ(RunProgram({"promtool", "check", "config", dir + "/prometheus.yml"}, "", &out), 0)
      << out;
}

TEST(DeployFilesTest, RuntimeImageInstallsEveryLibraryTheBinaryLinks) {
  const std::string dockerfile = ReadFileOrDie(SourcePath("deploy/docker/Dockerfile"));
  const size_t runtime = dockerfile.find("AS runtime");
  ASSERT_NE(runtime, std::string::npos);
  const size_t install = dockerfile.find("--no-install-recommends", runtime);
  const size_t end = dockerfile.find("&& update-alternatives", install);
  ASSERT_NE(end, std::string::npos);
  std::vector<std::string> listed;
  for (absl::string_view w :
       absl::StrSplit(dockerfile.substr(install + 23, end - install - 23), absl::ByAnyChar(" \\\n"),
                      absl::SkipEmpty())) {
    listed.emplace_back(w);
  }
  // What apt installs for them: the list and its dependencies, followed
  // through the installed packages' Depends and Pre-Depends (dpkg's status).
  std::string status;
  ASSERT_EQ(RunProgram({"dpkg-query", "-W", "-f=${Package}\t${Pre-Depends}, ${Depends}\n"}, "",
                       &status, 60),
            0);
  std::map<std::string, std::vector<std::string>> depends;
  for (absl::string_view line : absl::StrSplit(status, '\n', absl::SkipEmpty())) {
    const std::vector<absl::string_view> parts = absl::StrSplit(line, '\t');
    if (parts.size() != 2) continue;
    std::vector<std::string>& d = depends[std::string(parts[0])];
    for (absl::string_view dep : absl::StrSplit(parts[1], absl::ByAnyChar(",|"), absl::SkipEmpty())) {
      dep = absl::StripAsciiWhitespace(dep);
      const size_t cut = dep.find_first_of(" :(");
      if (!dep.empty()) d.emplace_back(dep.substr(0, cut));
    }
  }
  std::set<std::string> installed;
  std::vector<std::string> pending = listed;
  while (!pending.empty()) {
    const std::string p = pending.back();
    pending.pop_back();
    if (!installed.insert(p).second) continue;
    const auto it = depends.find(p);
    if (it != depends.end()) pending.insert(pending.end(), it->second.begin(), it->second.end());
  }
  for (const std::string& p : listed) {
    EXPECT_TRUE(depends.count(p)) << p << " (runtime stage) is not a Debian package installed here";
  }
  // The packages of the libraries the built binary links.
  std::string ldd;
  ASSERT_EQ(RunProgram({"ldd", CrowdrlBinary()}, "", &ldd), 0) << ldd;
  std::vector<std::string> query = {"dpkg", "-S"};
  for (absl::string_view line : absl::StrSplit(ldd, '\n')) {
    const size_t arrow = line.find("=> /");
    if (arrow == absl::string_view::npos) continue;
    const std::string lib(line.substr(arrow + 3, line.find(" (") - arrow - 3));
    // A sanitizer build (scripts/sanitize.sh) links the sanitizer runtimes,
    // which the image's release build does not.
    const std::string name = fs::path(lib).filename().string();
    if (absl::StartsWith(name, "libasan.") || absl::StartsWith(name, "libubsan.") ||
        absl::StartsWith(name, "libtsan.") || absl::StartsWith(name, "liblsan.")) {
      continue;
    }
    query.push_back(fs::canonical(lib).string());
  }
  std::string owners;
  RunProgram(query, "", &owners, 60);  // exit 1 when some file has no package
  int checked = 0;
  for (absl::string_view line : absl::StrSplit(owners, '\n', absl::SkipEmpty())) {
    const size_t colon = line.find(": /");
    if (colon == absl::string_view::npos) continue;
    const absl::string_view owner = line.substr(0, colon);  // "pkg" or "pkg:arch"
    const std::string package(owner.substr(0, owner.find(':')));
    EXPECT_TRUE(installed.count(package)) << line << ": the runtime stage does not install "
                                          << package;
    ++checked;
  }
  EXPECT_GE(checked, 10);
}

}  // namespace
}  // namespace crowdrl::testing
