#include "status_query.hpp"

#include <algorithm>
#include <future>
#include <map>
#include <random>
#include <set>

#include <fmt/format.h>

#include <icom/domain.hpp>
#include <icom/error.hpp>

#include "compage/system.hpp"
#include "control_protocol.hpp"
#include "run_lock.hpp"

namespace compage::runtime {

using json = nlohmann::json;

namespace {

struct Target {
  std::string host;
  std::string process;  // "" = main
  pid_t launcher = 0;   // the run's launcher; 0 in a multi-host system
};

// One process's document, or why there is none.
json ask(icom::Domain& domain, const SystemConfig& config, const Target& target,
         std::chrono::milliseconds timeout) {
  json out{{"host", target.host}, {"process", process_label(target.process)}, {"reachable", false}};
  if (target.launcher > 0) out["launcher"] = target.launcher;
  try {
    auto requester = domain.requester<ControlRequest, ControlReply>(
        control_options(config, control_topic(target.host, target.process, target.launcher)));
    ControlRequest request;
    request.token = std::random_device{}() | (std::uint64_t{std::random_device{}()} << 32);
    std::string text;
    std::uint32_t pages = 1;
    for (std::uint32_t page = 0; page < pages; ++page) {
      request.page = page;
      auto reply = requester.request(request, timeout);
      if (!reply) {
        out["error"] = reply.error().code() == icom::Errc::timeout
                           ? fmt::format("no reply within {} ms (not running?)", timeout.count())
                           : reply.error().message();
        return out;
      }
      const ControlReply& r = **reply;
      if (r.magic != control_magic || r.version != control_version || r.size > sizeof r.text ||
          r.page != page || r.token != request.token || (r.code == 0 && (r.pages == 0 || r.pages > 4096))) {
        out["error"] = "a malformed reply";
        return out;
      }
      if (r.code != 0) {
        out["error"] = std::string(r.text, r.size);
        return out;
      }
      pages = r.pages;
      text.append(r.text, r.size);
    }
    auto doc = json::parse(text, nullptr, false);
    if (doc.is_discarded() || !doc.is_object()) {
      out["error"] = "a reply that is not a JSON object";
      return out;
    }
    doc["reachable"] = true;
    doc["host"] = target.host;
    if (target.launcher > 0 && doc.value("launcher", 0) != target.launcher) {
      out["error"] = fmt::format("a reply from another run (launcher {})", doc.value("launcher", 0));
      return out;
    }
    return doc;
  } catch (const icom::Error& e) {
    out["error"] = e.what();
    return out;
  }
}

const json* find_named(const json& array, const std::string& name) {
  if (!array.is_array()) return nullptr;
  for (const auto& item : array) {
    if (item.is_object() && item.value("name", std::string()) == name) return &item;
  }
  return nullptr;
}

double number(const json& object, const char* key) {
  const auto it = object.find(key);
  return it != object.end() && it->is_number() ? it->get<double>() : 0.0;
}

// Asks every target at once; the documents in the targets' order.
std::vector<json> ask_all(icom::Domain& domain, const SystemConfig& config,
                          const std::vector<Target>& targets, std::chrono::milliseconds timeout) {
  std::vector<std::future<json>> answers;
  for (const auto& target : targets) {
    answers.push_back(
        std::async(std::launch::async, [&, target] { return ask(domain, config, target, timeout); }));
  }
  std::vector<json> out;
  for (auto& a : answers) out.push_back(a.get());
  return out;
}

// One host: every run of the system there has a launcher in its lock file; its control
// topics carry that pid. Ask each launcher, keep the runs of this .ini's instances (a
// launcher that does not answer is kept: it says why), then ask their process groups.
json processes_on_this_host(icom::Domain& domain, const SystemConfig& config,
                            std::chrono::milliseconds timeout) {
  std::set<std::string> wanted;  // the instances of this .ini
  for (const auto& i : config.instances) wanted.insert(i.name);
  json processes = json::array();
  std::vector<Target> launchers;
  const std::string host = config.hosts.empty() ? std::string() : config.hosts.front().name;
  for (const pid_t pid : running_launchers(config.name)) launchers.push_back({host, "", pid});
  if (launchers.empty()) {
    processes.push_back(
        {{"host", host},
         {"process", "main"},
         {"reachable", false},
         {"error", fmt::format("not running: no launcher of system '{}' on this host", config.name)}});
  }
  std::vector<Target> groups;
  for (auto& doc : ask_all(domain, config, launchers, timeout)) {
    const pid_t pid = doc.value("launcher", 0);
    bool mine = !doc.value("reachable", false);
    std::vector<std::string> group_names;
    for (const auto& i : doc.value("instances", json::array()))
      mine = mine || (i.is_object() && wanted.count(i.value("name", "")) > 0);
    for (const auto& g : doc.value("groups", json::array())) {
      group_names.push_back(g.value("name", ""));
      for (const auto& i : g.value("instances", json::array())) {
        mine = mine || (i.is_string() && wanted.count(i.get<std::string>()) > 0);
      }
    }
    if (!doc.value("reachable", false)) {
      for (const auto& p : config.processes) group_names.push_back(p.name);
    }
    if (!mine) continue;
    for (const auto& g : group_names) {
      if (!g.empty()) groups.push_back({host, g, pid});
    }
    processes.push_back(std::move(doc));
  }
  for (auto& doc : ask_all(domain, config, groups, timeout)) processes.push_back(std::move(doc));
  return processes;
}

// Several hosts: the main process and every process group of each host, over DDS.
json processes_on_hosts(icom::Domain& domain, const SystemConfig& config, std::chrono::milliseconds timeout) {
  json processes = json::array();
  std::vector<Target> targets;
  for (const auto& h : config.hosts) {
    targets.push_back({h.name, ""});
    for (const auto& p : config.processes) {
      if (p.host == h.name) targets.push_back({h.name, p.name});
    }
  }
  for (auto& doc : ask_all(domain, config, targets, timeout)) processes.push_back(std::move(doc));
  return processes;
}

// Each instance of the .ini with the state its process reports.
json instance_entries(const SystemConfig& config, const json& processes) {
  // Which document answers for which instance: a reachable process that reports it, else
  // the (unreachable) process the .ini places it in.
  std::map<std::string, const json*> doc_of;
  std::map<std::string, const json*> group_of;  // the launcher's entry of its process group
  static const json none = json::array();
  const auto array_at = [](const json& object, const char* key) -> const json& {
    const auto it = object.find(key);
    return it != object.end() && it->is_array() ? *it : none;
  };
  for (const auto& p : processes) {
    if (!p.value("reachable", false)) continue;
    for (const auto& i : array_at(p, "instances")) {
      if (i.is_object()) doc_of.emplace(i.value("name", ""), &p);
    }
    for (const auto& g : array_at(p, "groups")) {
      if (!g.is_object()) continue;
      for (const auto& i : array_at(g, "instances")) {
        if (i.is_string()) group_of.emplace(i.get<std::string>(), &g);
      }
    }
  }
  const auto process_doc = [&](const std::string& host, const std::string& process) -> const json* {
    for (const auto& p : processes) {
      if (p.value("host", std::string()) == host &&
          p.value("process", std::string()) == process_label(process))
        return &p;
    }
    return nullptr;
  };
  json instances = json::array();
  for (const auto& i : config.instances) {
    json out{{"name", i.name},
             {"component", i.component},
             {"host", i.host},
             {"process", process_label(i.process)}};
    const auto found = doc_of.find(i.name);
    const json* doc = found != doc_of.end() ? found->second : process_doc(i.host, i.process);
    const auto g = group_of.find(i.name);
    const json* group = g != group_of.end() ? g->second : nullptr;
    out["restarts"] = group != nullptr ? group->value("restarts", 0) : 0;
    if (doc != nullptr && doc->value("reachable", false)) {
      out["pid"] = doc->value("pid", 0);
      if (const json* s = find_named((*doc)["instances"], i.name)) {
        out["state"] = s->value("state", std::string("?"));
        out["loop"] = s->value("loop", json::object());
        out["ports"] = s->value("ports", json::array());
        if (s->contains("error")) out["error"] = (*s)["error"];
      } else {
        out["state"] = "unknown";
      }
    } else {
      out["state"] =
          group != nullptr ? group->value("state", std::string("unreachable")) : std::string("unreachable");
      if (doc != nullptr && doc->contains("error")) out["error"] = (*doc)["error"];
    }
    instances.push_back(std::move(out));
  }
  return instances;
}

// One topic's traffic, summed over the ports of `instances` on it.
json topic_entry(const TopicConfig& t, const json& instances) {
  const auto pattern = t.options.pattern;
  json out{{"name", t.name},
           {"pattern", pattern == icom::Pattern::pub_sub     ? "PUB-SUB"
                       : pattern == icom::Pattern::push_pull ? "PUSH-PULL"
                                                             : "REQ-REP"}};
  std::string transport(icom::to_string(t.options.transport));
  if (!t.host_transports.empty()) {
    transport.clear();
    for (const auto& [host, tr] : t.host_transports) {
      transport += fmt::format("{}{} on {}", transport.empty() ? "" : ", ", icom::to_string(tr), host);
    }
  }
  out["transport"] = transport;
  double rate = 0;
  double bytes_rate = 0;
  std::uint64_t messages = 0;
  std::uint64_t dropped = 0;
  std::uint64_t skipped = 0;
  std::uint64_t timeouts = 0;
  double latency_p50 = -1;
  double latency_p99 = -1;
  // A writer outside the system (an external topic): the readers' counts stand in, the
  // busiest subscriber's (each sees every message) or every puller's together.
  bool writer_seen = false;
  double reader_rate = 0;
  double reader_bytes_rate = 0;
  std::uint64_t reader_messages = 0;
  const bool each_reader_sees_all = pattern == icom::Pattern::pub_sub;
  for (const auto& i : instances) {
    if (!i.contains("ports")) continue;
    for (const auto& p : i["ports"]) {
      if (p.value("topic", std::string()) != t.name) continue;
      const std::string kind = p.value("kind", std::string());
      const bool writer = kind == "publisher" || kind == "pusher" || kind == "requester";
      if (writer) {
        writer_seen = true;
        rate += number(p, "messages_per_s");
        bytes_rate += number(p, "bytes_per_s");
        messages += p.value("messages", std::uint64_t{0});
        dropped += p.value("dropped", std::uint64_t{0});
      } else {
        skipped += p.value("skipped", std::uint64_t{0});
        const auto m = p.value("messages", std::uint64_t{0});
        reader_rate = each_reader_sees_all ? std::max(reader_rate, number(p, "messages_per_s"))
                                           : reader_rate + number(p, "messages_per_s");
        reader_bytes_rate = each_reader_sees_all ? std::max(reader_bytes_rate, number(p, "bytes_per_s"))
                                                 : reader_bytes_rate + number(p, "bytes_per_s");
        reader_messages = each_reader_sees_all ? std::max(reader_messages, m) : reader_messages + m;
        if (p.contains("latency_p50_us")) latency_p50 = std::max(latency_p50, number(p, "latency_p50_us"));
        if (p.contains("latency_p99_us")) latency_p99 = std::max(latency_p99, number(p, "latency_p99_us"));
      }
      timeouts += p.value("timeouts", std::uint64_t{0});
    }
  }
  if (!writer_seen) {
    rate = reader_rate;
    bytes_rate = reader_bytes_rate;
    messages = reader_messages;
  }
  out["messages"] = messages;
  out["messages_per_s"] = rate;
  out["bytes_per_s"] = bytes_rate;
  out["dropped"] = dropped;
  out["skipped"] = skipped;
  out["timeouts"] = timeouts;
  if (latency_p50 >= 0) out["latency_p50_us"] = latency_p50;  // the slowest reader's
  if (latency_p99 >= 0) out["latency_p99_us"] = latency_p99;
  return out;
}

json processes_of(icom::Domain& domain, const SystemConfig& config, std::chrono::milliseconds timeout) {
  return config.hosts.size() <= 1 ? processes_on_this_host(domain, config, timeout)
                                  : processes_on_hosts(domain, config, timeout);
}

}  // namespace

json query_status(const SystemConfig& config, std::chrono::milliseconds timeout) {
  icom::Domain domain(icom_domain_name(config.name), icom::Transport::shm, config.dds);
  json processes = processes_of(domain, config, timeout);
  json instances = instance_entries(config, processes);
  json topics = json::array();
  for (const auto& t : config.topics) topics.push_back(topic_entry(t, instances));
  for (auto& p : processes) p.erase("instances");  // merged into `instances` above
  return json{{"system", config.name},
              {"processes", std::move(processes)},
              {"instances", std::move(instances)},
              {"topics", std::move(topics)}};
}

namespace {
std::string human_rate(double per_second, const char* unit) {
  if (per_second >= 1e9) return fmt::format("{:.1f} G{}", per_second / 1e9, unit);
  if (per_second >= 1e6) return fmt::format("{:.1f} M{}", per_second / 1e6, unit);
  if (per_second >= 1e3) return fmt::format("{:.1f} k{}", per_second / 1e3, unit);
  return fmt::format("{:.1f} {}", per_second, unit);
}
}  // namespace

std::string format_status(const json& status) {
  std::string out = fmt::format("system {}\n\n", status.value("system", std::string("?")));
  out += fmt::format("{:<10} {:<14} {:>8} {:>9}  {}\n", "HOST", "PROCESS", "PID", "UPTIME", "");
  for (const auto& p : status["processes"]) {
    const bool up = p.value("reachable", false);
    out += fmt::format("{:<10} {:<14} {:>8} {:>9}  {}\n",
                       p.value("host", std::string()).empty() ? "-" : p.value("host", std::string()),
                       p.value("process", std::string()), up ? std::to_string(p.value("pid", 0)) : "-",
                       up ? fmt::format("{:.1f} s", number(p, "uptime_s")) : "-",
                       up ? "" : "not reachable: " + p.value("error", std::string()));
  }
  out += fmt::format("\n{:<20} {:<16} {:<10} {:<14} {:>8} {:<10} {:>4} {:>11} {:>11}\n", "INSTANCE",
                     "COMPONENT", "HOST", "PROCESS", "PID", "STATE", "RST", "LOOP", "JITTER");
  for (const auto& i : status["instances"]) {
    const json loop = i.value("loop", json::object());
    const double rate = number(loop, "rate_hz");
    out += fmt::format("{:<20} {:<16} {:<10} {:<14} {:>8} {:<10} {:>4} {:>11} {:>11}\n",
                       i.value("name", std::string()), i.value("component", std::string()),
                       i.value("host", std::string()).empty() ? "-" : i.value("host", std::string()),
                       i.value("process", std::string()),
                       i.contains("pid") ? std::to_string(i.value("pid", 0)) : "-",
                       i.value("state", std::string()), i.value("restarts", 0),
                       rate > 0 ? fmt::format("{:.1f} Hz", rate) : "-",
                       rate > 0 ? fmt::format("{:.1f} us", number(loop, "jitter_us")) : "-");
  }
  out += fmt::format("\n{:<28} {:<9} {:<34} {:>9} {:>11} {:>8} {:>8} {:>17}\n", "TOPIC", "PATTERN",
                     "TRANSPORT", "MSG/S", "BYTES/S", "DROPPED", "SKIPPED", "LATENCY p50/p99");
  for (const auto& t : status["topics"]) {
    out += fmt::format(
        "{:<28} {:<9} {:<34} {:>9} {:>11} {:>8} {:>8} {:>17}\n", t.value("name", std::string()),
        t.value("pattern", std::string()), t.value("transport", std::string()),
        fmt::format("{:.1f}", number(t, "messages_per_s")), human_rate(number(t, "bytes_per_s"), "B"),
        t.value("dropped", std::uint64_t{0}), t.value("skipped", std::uint64_t{0}),
        t.contains("latency_p50_us")
            ? fmt::format("{:.1f}/{:.1f} us", number(t, "latency_p50_us"), number(t, "latency_p99_us"))
            : std::string("-"));
  }
  return out;
}

}  // namespace compage::runtime
