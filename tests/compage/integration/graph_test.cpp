// `compage graph`: the real executable draws systems as Graphviz DOT. Clusters by host and
// process, one node per replica, edges labelled with topic, pattern and transport (bridged
// and DDS edges across hosts, REQ-REP drawn both ways), topic nodes for ends outside the
// file, byte-identical output for the same input, `dot` parsing it, and the errors.

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <optional>

#include "test_support.hpp"

namespace {

using compage_test::TempDir;
using ::testing::HasSubstr;
using ::testing::Not;
using namespace std::chrono_literals;
namespace fs = compage_test::fs;

const std::string plugins = fs::path(COMPAGE_TEST_PORTS_PLUGIN).parent_path().string();

struct Result {
  int code = -1;
  std::string out;
  std::string err;
};

// Runs `compage ARGS...` (no shell), stdout and stderr kept apart; `path`: PATH for it.
Result compage_cli(const TempDir& dir, const std::vector<std::string>& args,
                   const std::optional<std::string>& path = std::nullopt) {
  static int runs = 0;
  const auto out_file = dir / ("cli-" + std::to_string(++runs) + ".out");
  const auto err_file = dir / ("cli-" + std::to_string(runs) + ".err");
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> all{COMPAGE_TEST_CLI};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_text;
  for (char** e = environ; *e != nullptr; ++e) {
    if (path && std::string_view(*e).starts_with("PATH=")) continue;
    env_text.emplace_back(*e);
  }
  if (path) env_text.push_back("PATH=" + *path);
  std::vector<char*> envp;
  for (auto& e : env_text) envp.push_back(e.data());
  envp.push_back(nullptr);
  pid_t pid = -1;
  Result result;
  if (posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), envp.data()) == 0) {
    result.code = compage_test::wait_exit(pid, 30s);
  }
  posix_spawn_file_actions_destroy(&actions);
  result.out = compage_test::read_file(out_file);
  result.err = compage_test::read_file(err_file);
  return result;
}

Result graph(const TempDir& dir, const fs::path& ini, std::vector<std::string> extra = {}) {
  std::vector<std::string> args{"graph", ini.string(), "-P", plugins};
  args.insert(args.end(), extra.begin(), extra.end());
  return compage_cli(dir, args);
}

bool dot_installed() {
  const char* path = std::getenv("PATH");
  std::string_view dirs = path != nullptr ? path : "";
  while (!dirs.empty()) {
    const auto colon = dirs.find(':');
    const fs::path dir(std::string(dirs.substr(0, colon)));
    if (!dir.empty() && ::access((dir / "dot").c_str(), X_OK) == 0) return true;
    dirs = colon == std::string_view::npos ? std::string_view() : dirs.substr(colon + 1);
  }
  return false;
}

using compage_test::unique;

// Two process groups, a replicated puller and a PUB-SUB pair in the main process.
std::string groups_ini(const std::string& system) {
  return "[system]\nname = " + system +
         "\n"
         "[number_pusher:src]\nrate_hz = 200\nout.out = cell/work.v2\nprocess = prod\n"
         "[number_puller:relay]\nreplicas = 2\nin.in = cell/work.v2\nprocess = workers\n"
         "[process:workers]\nrestart = always\n"
         "[number_source:pub]\nout.out = numbers\n"
         "[number_sink:mon]\nin.in = numbers\n";
}

// [host:a] and [host:b]: numbers read on both hosts (bridged), jobs only on b (dds).
std::string hosts_ini(const std::string& system) {
  return "[system]\nname = " + system +
         "\n"
         "[host:a]\naddress = 10.9.0.1\n"
         "[host:b]\naddress = 10.9.0.2\n"
         "[number_source:src]\nout.out = numbers\n"
         "[number_sink:near]\nin.in = numbers\n"
         "[number_sink:far]\nhost = b\nin.in = numbers\n"
         "[number_pusher:push]\nout.out = jobs\n"
         "[number_puller:pull]\nhost = b\nin.in = jobs\n";
}

TEST(Graph, ProcessGroupsAndReplicasAsClustersAndEdges) {
  TempDir dir;
  const std::string system = unique("graph-groups");
  const auto ini = dir.write("groups.ini", groups_ini(system));
  const auto r = graph(dir, ini);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto& dot = r.out;
  EXPECT_THAT(dot, HasSubstr("digraph \"" + system + "\" {"));
  EXPECT_THAT(dot, HasSubstr("subgraph \"cluster_process::\" {\n    label=\"main process\\n(compage run)\""));
  EXPECT_THAT(dot, HasSubstr("subgraph \"cluster_process::prod\" {\n    label=\"process prod\""));
  EXPECT_THAT(
      dot,
      HasSubstr("subgraph \"cluster_process::workers\" {\n    label=\"process workers\\nrestart always\""));
  EXPECT_THAT(dot, HasSubstr("\"instance:src\" [label=\"src\\nnumber_pusher\\nperiodic 200 Hz\"]"));
  EXPECT_THAT(dot, HasSubstr("\"instance:relay#0\" [label=\"relay#0\\nnumber_puller\"]"));
  EXPECT_THAT(dot, HasSubstr("\"instance:relay#1\" [label=\"relay#1\\nnumber_puller\"]"));
  EXPECT_THAT(dot, Not(HasSubstr("\"instance:relay\"")));
  // One edge per writer and reader: the pusher to both replicas, over shm between processes.
  EXPECT_THAT(dot,
              HasSubstr("\"instance:src\" -> \"instance:relay#0\" [label=\"cell/work.v2\\nPUSH-PULL, shm\""));
  EXPECT_THAT(dot,
              HasSubstr("\"instance:src\" -> \"instance:relay#1\" [label=\"cell/work.v2\\nPUSH-PULL, shm\""));
  EXPECT_THAT(dot, HasSubstr("\"instance:pub\" -> \"instance:mon\" [label=\"numbers\\nPUB-SUB, inproc\""));
  EXPECT_THAT(dot, Not(HasSubstr("dir=both")));
  // The replicas sit in their group's cluster, the pair in the main one.
  const auto workers = dot.find("\"cluster_process::workers\"");
  const auto main_cluster = dot.find("\"cluster_process::\"");
  EXPECT_GT(dot.find("\"instance:relay#1\" [label"), workers);
  EXPECT_LT(dot.find("\"instance:mon\" [label"), dot.find("\"cluster_process::prod\""));
  EXPECT_GT(dot.find("\"instance:mon\" [label"), main_cluster);

  // Deterministic, and -o writes the same bytes.
  const auto again = graph(dir, ini);
  EXPECT_EQ(again.out, dot);
  const auto file = dir / "groups.dot";
  const auto to_file = graph(dir, ini, {"-o", file.string()});
  ASSERT_EQ(to_file.code, 0) << to_file.err;
  EXPECT_EQ(to_file.out, "");
  EXPECT_EQ(compage_test::read_file(file), dot);
}

TEST(Graph, TwoHostsGetHostClustersDdsAndBridgedEdges) {
  TempDir dir;
  const auto ini = dir.write("hosts.ini", hosts_ini(unique("graph-hosts")));
  const auto r = graph(dir, ini);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto& dot = r.out;
  EXPECT_THAT(dot, HasSubstr("subgraph \"cluster_host:a\" {\n    label=\"host a\\n10.9.0.1\""));
  EXPECT_THAT(dot, HasSubstr("subgraph \"cluster_host:b\" {\n    label=\"host b\\n10.9.0.2\""));
  EXPECT_THAT(
      dot,
      HasSubstr("subgraph \"cluster_process:b:\" {\n      label=\"main process\\n(compage run --host b)\""));
  EXPECT_GT(dot.find("\"instance:far\" [label"), dot.find("\"cluster_host:b\""));
  EXPECT_LT(dot.find("\"instance:near\" [label"), dot.find("\"cluster_host:b\""));
  // PUB-SUB read on the writers' host too: zero copy there, bridged to DDS for host b.
  EXPECT_THAT(dot, HasSubstr("\"instance:src\" -> \"instance:near\" [label=\"numbers\\nPUB-SUB, inproc\""));
  EXPECT_THAT(
      dot, HasSubstr(
               "\"instance:src\" -> \"instance:far\" [label=\"numbers\\nPUB-SUB, inproc -> dds (bridged)\""));
  EXPECT_THAT(dot, HasSubstr("\"instance:push\" -> \"instance:pull\" [label=\"jobs\\nPUSH-PULL, dds\""));

  // --host b: only b's part; the writers on a become topic nodes.
  const auto part = graph(dir, ini, {"--host", "b"});
  ASSERT_EQ(part.code, 0) << part.err;
  EXPECT_THAT(part.out, Not(HasSubstr("\"instance:src\"")));
  EXPECT_THAT(part.out, Not(HasSubstr("\"cluster_host:a\"")));
  EXPECT_THAT(part.out, HasSubstr("\"topic:numbers\" [label=\"numbers\\nwriters on host a\""));
  EXPECT_THAT(part.out, HasSubstr("\"topic:numbers\" -> \"instance:far\" [label=\"numbers\\nPUB-SUB, dds\""));
  EXPECT_THAT(part.out, HasSubstr("\"topic:jobs\" -> \"instance:pull\" [label=\"jobs\\nPUSH-PULL, dds\""));
}

TEST(Graph, RequestReplyBothWaysAndExternalTopicNodes) {
  TempDir dir;
  const auto ini =
      dir.write("rr.ini", "[system]\nname = " + unique("graph-rr") +
                              "\n"
                              "[adder_client:client]\nrate_hz = 10\nout.service = sums\n"
                              "[adder_server:adder]\nin.service = sums\n"
                              "[number_sink:mon]\nin.in = outside\n"
                              "[topic:outside]\nexternal = true\n"
                              "[number_source:pub]\n");  // out.out defaults to pub/out, read by nobody
  const auto r = graph(dir, ini);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto& dot = r.out;
  EXPECT_THAT(dot, HasSubstr("\"instance:client\" -> \"instance:adder\" [label=\"sums\\nREQ-REP, inproc\""));
  EXPECT_THAT(
      dot, HasSubstr("tooltip=\"ports_test::AddRequest -> ports_test::AddReply\", style=dashed, dir=both"));
  EXPECT_THAT(dot, HasSubstr("\"topic:outside\" [label=\"outside\\nexternal (writers outside this file)\""));
  EXPECT_THAT(dot, HasSubstr("\"topic:outside\" -> \"instance:mon\" [label=\"outside\\nPUB-SUB, shm\""));
  EXPECT_THAT(dot, HasSubstr("\"topic:pub/out\" [label=\"pub/out\\nno reader\""));
  EXPECT_THAT(dot, HasSubstr("\"instance:pub\" -> \"topic:pub/out\" [label=\"pub/out\\nPUB-SUB, inproc\""));
}

TEST(Graph, DotParsesItAndQuotesAndBackslashesAreEscaped) {
  if (!dot_installed()) GTEST_SKIP() << "Graphviz `dot` is not installed";
  TempDir dir;
  // The file name shows in the graph's title: a quote and a backslash in it must be escaped.
  const auto weird = dir.write("we\"ird\\name.ini", groups_ini(unique("graph-weird")));
  const auto hosts = dir.write("hosts.ini", hosts_ini(unique("graph-dot-hosts")));
  for (const auto& ini : {weird, hosts}) {
    const auto dot_file = dir / (ini.stem().string() + ".dot");
    const auto svg_file = dir / (ini.stem().string() + ".svg");
    const auto r = graph(dir, ini, {"-o", dot_file.string(), "--svg", svg_file.string()});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.err, "");
    const auto svg = compage_test::read_file(svg_file);
    EXPECT_THAT(svg, HasSubstr("<svg"));
    EXPECT_THAT(svg, HasSubstr("PUSH&#45;PULL"));  // dot writes '-' as &#45;
    if (ini == weird) {
      EXPECT_THAT(compage_test::read_file(dot_file), HasSubstr("we\\\"ird\\\\name.ini"));
      EXPECT_THAT(svg, HasSubstr("relay#1"));
      EXPECT_THAT(svg, HasSubstr("we&quot;ird\\name.ini"));
    } else {
      EXPECT_THAT(svg, HasSubstr("inproc &#45;&gt; dds (bridged)"));
    }
  }
}

TEST(Graph, SvgWithoutDotIsAClearError) {
  TempDir dir;
  const auto ini = dir.write("groups.ini", groups_ini(unique("graph-nodot")));
  const auto empty = dir / "empty-bin";
  fs::create_directory(empty);
  const auto svg = dir / "out.svg";
  const auto r =
      compage_cli(dir, {"graph", ini.string(), "-P", plugins, "--svg", svg.string()}, empty.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("compage: error: cannot write " + svg.string() +
                               ": the Graphviz program 'dot' is not installed"));
  EXPECT_THAT(r.err, HasSubstr("apt-get install graphviz"));
  EXPECT_FALSE(fs::exists(svg));
}

TEST(Graph, DotThatFailsIsARunTimeFailure) {
  if (!dot_installed()) GTEST_SKIP() << "Graphviz `dot` is not installed";
  TempDir dir;
  const auto ini = dir.write("groups.ini", groups_ini(unique("graph-dotfail")));
  const auto svg = dir / "no-such-dir" / "out.svg";
  const auto r = graph(dir, ini, {"--svg", svg.string()});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.out, "");  // with --svg and no -o, no DOT on standard output
  EXPECT_THAT(r.err, HasSubstr("compage: error: dot failed writing " + svg.string() + " (exit code"));
}

TEST(Graph, BadIniExitsTwoWithTheMessagesOfValidate) {
  TempDir dir;
  const auto ini = dir.write("bad.ini", "[system]\nname = " + unique("graph-bad") +
                                            "\n"
                                            "[number_sink:mon]\nin.in = numbers\nrate = 3\n");
  const auto r = graph(dir, ini);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.out, "");
  EXPECT_THAT(r.err,
              HasSubstr("compage: error: " + ini.string() + ":5: [number_sink:mon] unknown key 'rate'"));
  const auto validate = compage_cli(dir, {"validate", ini.string(), "-P", plugins});
  EXPECT_EQ(validate.code, 2);
  EXPECT_EQ(r.err, validate.err);
}

}  // namespace
