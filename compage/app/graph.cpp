#include "graph.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <map>
#include <set>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

namespace compage::cli {

namespace {

struct End {
  const InstanceConfig* instance;
  const Port* port;
};

// The ends of one topic: those drawn, and the hosts of those left out by GraphOptions::only_host.
struct TopicEnds {
  std::vector<End> writers;
  std::vector<End> readers;
  std::set<std::string> writer_hosts_elsewhere;
  std::set<std::string> reader_hosts_elsewhere;
};

std::string pattern_label(icom::Pattern pattern) {
  switch (pattern) {
    case icom::Pattern::pub_sub: return "PUB-SUB";
    case icom::Pattern::push_pull: return "PUSH-PULL";
    case icom::Pattern::req_rep: return "REQ-REP";
  }
  return "?";
}

icom::Transport transport_on(const TopicConfig& topic, const std::string& host) {
  if (const auto it = topic.host_transports.find(host); it != topic.host_transports.end()) return it->second;
  return topic.options.transport;
}

const char* transport_color(icom::Transport transport) {
  switch (transport) {
    case icom::Transport::shm: return "#1f5fbf";
    case icom::Transport::dds: return "#2e8b57";
    case icom::Transport::inproc:
    case icom::Transport::automatic: break;
  }
  return "#444444";
}

// From the writers' host to the readers' host: "shm", or "inproc -> dds (bridged)" where the
// two hosts use different transports.
std::string transport_label(const TopicConfig& topic, const std::string& from_host,
                            const std::string& to_host) {
  const auto from = transport_on(topic, from_host);
  const auto to = transport_on(topic, to_host);
  if (from == to) return std::string(icom::to_string(from));
  return fmt::format("{} -> {}{}", icom::to_string(from), icom::to_string(to),
                     topic.bridge_dds ? " (bridged)" : "");
}

std::string format_rate(Duration period) {
  const double hz =
      1e9 / static_cast<double>(std::chrono::duration_cast<std::chrono::nanoseconds>(period).count());
  return fmt::format("periodic {:.6g} Hz", hz);
}

std::string instance_id(const InstanceConfig& instance) {
  return dot_quoted("instance:" + instance.name);
}
std::string topic_id(const TopicConfig& topic) {
  return dot_quoted("topic:" + topic.name);
}

class DotWriter {
 public:
  DotWriter(const SystemConfig& config, const GraphOptions& options) : config_(config), options_(options) {}

  std::string write() {
    collect_ends();
    out_ += fmt::format("digraph {} {{\n", dot_quoted(config_.name));
    out_ += fmt::format(
        "  graph [label={}, labelloc=t, rankdir=LR, fontname=\"Helvetica\", fontsize=14, nodesep=0.4, "
        "ranksep=0.9];\n",
        dot_quoted(title()));
    out_ +=
        "  node [shape=box, style=\"rounded,filled\", fillcolor=\"#eef3fb\", color=\"#5b6b84\", "
        "fontname=\"Helvetica\", fontsize=11];\n"
        "  edge [fontname=\"Helvetica\", fontsize=9];\n";
    if (config_.hosts.empty()) {
      write_processes("", "  ");
    } else {
      for (const auto& host : config_.hosts) {
        if (!drawn_host(host.name)) continue;
        out_ += fmt::format("  subgraph {} {{\n", dot_quoted("cluster_host:" + host.name));
        out_ += fmt::format("    label={}; style=\"rounded,bold\"; color=\"#2e8b57\"; fontsize=13;\n",
                            dot_quoted(host.address.empty() ? "host " + host.name
                                                            : "host " + host.name + "\n" + host.address));
        write_processes(host.name, "    ");
        out_ += "  }\n";
      }
    }
    for (const auto& topic : config_.topics) write_topic(topic);
    out_ += "}\n";
    return std::move(out_);
  }

 private:
  bool drawn_host(const std::string& host) const {
    return options_.only_host.empty() || config_.hosts.empty() || host == options_.only_host;
  }

  std::string title() const {
    std::string text = fmt::format("system '{}'", config_.name);
    if (!config_.file.empty()) text += fmt::format(" ({})", config_.file);
    if (!options_.only_host.empty() && !config_.hosts.empty())
      text += fmt::format(", the part on host {}", options_.only_host);
    return text;
  }

  void collect_ends() {
    for (const auto& instance : config_.instances) {
      if (instance.info == nullptr || instance.info->ports == nullptr) continue;
      const bool drawn = drawn_host(instance.host);
      for (const auto& port : *instance.info->ports) {
        const auto wired = instance.wiring.find(port.name);
        const std::string topic =
            wired != instance.wiring.end()
                ? wired->second
                : (is_output(port.kind) ? instance.section + "/" + port.name : std::string());
        if (topic.empty() || config_.topic(topic) == nullptr) continue;
        auto& ends = ends_[topic];
        if (drawn) {
          (is_output(port.kind) ? ends.writers : ends.readers).push_back({&instance, &port});
        } else {
          (is_output(port.kind) ? ends.writer_hosts_elsewhere : ends.reader_hosts_elsewhere)
              .insert(instance.host);
        }
      }
    }
  }

  void write_processes(const std::string& host, const std::string& indent) {
    const std::string on_host = host.empty() ? std::string() : " --host " + host;
    write_cluster(host, "", "main process\n(compage run" + on_host + ")", indent);
    for (const auto& process : config_.processes) {
      if (!host.empty() && process.host != host) continue;
      std::string label = "process " + process.name;
      if (process.restart != RestartPolicy::never)
        label += fmt::format("\nrestart {}", to_string(process.restart));
      write_cluster(host, process.name, label, indent);
    }
  }

  void write_cluster(const std::string& host, const std::string& process, const std::string& label,
                     const std::string& indent) {
    std::vector<const InstanceConfig*> members;
    for (const auto& instance : config_.instances) {
      if (instance.process == process && (config_.hosts.empty() || instance.host == host))
        members.push_back(&instance);
    }
    if (members.empty()) return;
    out_ += fmt::format("{}subgraph {} {{\n", indent, dot_quoted("cluster_process:" + host + ":" + process));
    out_ += fmt::format("{}  label={}; style={}; color=\"#5b6b84\"; fontsize=11;\n", indent,
                        dot_quoted(label), process.empty() ? "\"rounded\"" : "\"rounded,dashed\"");
    for (const auto* instance : members) {
      std::string text = instance->name + "\n" + instance->component;
      if (instance->period.count() > 0) text += "\n" + format_rate(instance->period);
      out_ += fmt::format("{}  {} [label={}];\n", indent, instance_id(*instance), dot_quoted(text));
    }
    out_ += indent + "}\n";
  }

  std::string edge_attributes(const TopicConfig& topic, const std::string& transport,
                              icom::Transport color_of) const {
    const auto pattern = topic.options.pattern;
    std::string type;
    if (const auto found = ends_.find(topic.name); found != ends_.end()) {
      const auto& any = !found->second.writers.empty() ? found->second.writers : found->second.readers;
      if (!any.empty()) type = any.front().port->type;
    }
    std::string attributes =
        fmt::format("label={}, color=\"{}\", fontcolor=\"{}\"",
                    dot_quoted(topic.name + "\n" + pattern_label(pattern) + ", " + transport),
                    transport_color(color_of), transport_color(color_of));
    if (!type.empty()) attributes += fmt::format(", tooltip={}", dot_quoted(type));
    if (pattern == icom::Pattern::req_rep) attributes += ", style=dashed, dir=both, arrowtail=odot";
    return attributes;
  }

  void write_topic(const TopicConfig& topic) {
    const auto found = ends_.find(topic.name);
    if (found == ends_.end()) return;
    const auto& ends = found->second;
    if (ends.writers.empty() && ends.readers.empty()) return;
    if (!ends.writers.empty() && !ends.readers.empty()) {
      for (const auto& writer : ends.writers) {
        for (const auto& reader : ends.readers) {
          out_ += fmt::format(
              "  {} -> {} [{}];\n", instance_id(*writer.instance), instance_id(*reader.instance),
              edge_attributes(topic, transport_label(topic, writer.instance->host, reader.instance->host),
                              transport_on(topic, reader.instance->host)));
        }
      }
      return;
    }
    // One side is not in the drawing: the topic gets a node of its own so the edges have an end.
    const bool missing_writers = ends.writers.empty();
    const auto& elsewhere = missing_writers ? ends.writer_hosts_elsewhere : ends.reader_hosts_elsewhere;
    std::string why;
    if (!elsewhere.empty()) {
      why = fmt::format("{} on host {}", missing_writers ? "writers" : "readers", fmt::join(elsewhere, ", "));
    } else if (topic.external) {
      why = fmt::format("external ({} outside this file)", missing_writers ? "writers" : "readers");
    } else {
      why = missing_writers ? "no writer" : "no reader";
    }
    out_ += fmt::format(
        "  {} [label={}, shape=box, style=\"rounded,dashed\", fillcolor=\"#ffffff\", fontsize=9, "
        "color=\"#888888\"];\n",
        topic_id(topic), dot_quoted(topic.name + "\n" + why));
    for (const auto& end : missing_writers ? ends.readers : ends.writers) {
      const std::string& host = end.instance->host;
      const auto attributes = edge_attributes(topic, std::string(icom::to_string(transport_on(topic, host))),
                                              transport_on(topic, host));
      if (missing_writers) {
        out_ += fmt::format("  {} -> {} [{}];\n", topic_id(topic), instance_id(*end.instance), attributes);
      } else {
        out_ += fmt::format("  {} -> {} [{}];\n", instance_id(*end.instance), topic_id(topic), attributes);
      }
    }
  }

  const SystemConfig& config_;
  const GraphOptions& options_;
  std::map<std::string, TopicEnds, std::less<>> ends_;
  std::string out_;
};

void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

int wait_for(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return status;
}

}  // namespace

std::string dot_quoted(std::string_view text) {
  std::string out;
  out.reserve(text.size() + 2);
  out += '"';
  for (const char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': break;
      default: out += c;
    }
  }
  out += '"';
  return out;
}

std::string graph_dot(const SystemConfig& config, const GraphOptions& options) {
  return DotWriter(config, options).write();
}

void render_svg(const std::string& dot_text, const std::filesystem::path& svg) {
  // stdin of dot, and a close-on-exec pipe that stays silent when execvp succeeds and carries
  // its errno when it fails: the only reliable way to tell "not installed" from "dot failed".
  int input[2] = {-1, -1};
  int exec_error[2] = {-1, -1};
  if (::pipe2(input, O_CLOEXEC) != 0 || ::pipe2(exec_error, O_CLOEXEC) != 0) {
    close_fd(input[0]);
    close_fd(input[1]);
    throw std::runtime_error(fmt::format("cannot create a pipe for dot: {}", std::strerror(errno)));
  }
  const std::string output_arg = "-o" + svg.string();  // one argument: a path starting with '-' stays a path
  std::vector<char*> argv{const_cast<char*>("dot"), const_cast<char*>("-Tsvg"),
                          const_cast<char*>(output_arg.c_str()), nullptr};
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int error = errno;
    for (int* fd : {&input[0], &input[1], &exec_error[0], &exec_error[1]}) close_fd(*fd);
    throw std::runtime_error(fmt::format("cannot start dot: fork: {}", std::strerror(error)));
  }
  if (pid == 0) {
    // Only async-signal-safe calls between fork and exec.
    if (::dup2(input[0], STDIN_FILENO) < 0) ::_exit(127);
    ::execvp("dot", argv.data());
    const int error = errno;
    [[maybe_unused]] const auto written = ::write(exec_error[1], &error, sizeof error);
    ::_exit(127);
  }
  close_fd(input[0]);
  close_fd(exec_error[1]);
  int exec_errno = 0;
  ssize_t got = 0;
  do {
    got = ::read(exec_error[0], &exec_errno, sizeof exec_errno);
  } while (got < 0 && errno == EINTR);
  close_fd(exec_error[0]);
  if (got == static_cast<ssize_t>(sizeof exec_errno)) {
    close_fd(input[1]);
    wait_for(pid);
    if (exec_errno == ENOENT) {
      throw DotNotFound(
          fmt::format("cannot write {}: the Graphviz program 'dot' is not installed (not found on "
                      "PATH); install it (apt-get install graphviz) or write DOT with -o and render it "
                      "elsewhere",
                      svg.string()));
    }
    throw DotNotFound(fmt::format("cannot write {}: cannot run the Graphviz program 'dot': {}", svg.string(),
                                  std::strerror(exec_errno)));
  }
  // dot may exit before reading everything (a bad output path): its exit status tells, not SIGPIPE.
  struct sigaction ignore {};
  struct sigaction previous {};
  ignore.sa_handler = SIG_IGN;
  ::sigaction(SIGPIPE, &ignore, &previous);
  std::size_t done = 0;
  while (done < dot_text.size()) {
    const ssize_t n = ::write(input[1], dot_text.data() + done, dot_text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    done += static_cast<std::size_t>(n);
  }
  close_fd(input[1]);
  ::sigaction(SIGPIPE, &previous, nullptr);
  const int status = wait_for(pid);
  if (status < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw std::runtime_error(fmt::format("dot failed writing {} ({})", svg.string(),
                                         status >= 0 && WIFEXITED(status)
                                             ? fmt::format("exit code {}", WEXITSTATUS(status))
                                             : std::string("killed by a signal")));
  }
}

}  // namespace compage::cli
