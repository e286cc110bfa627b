// Topics: [topic:NAME] sections (compage's `external` and icom's table of topic keys), the
// checks of every topic a port is wired to, and the transport `auto` resolves to by the
// placement of its endpoints.

#include <algorithm>

#include <fmt/format.h>

#include <icom/error.hpp>

#include "builtin_keys.hpp"
#include "text.hpp"

namespace compage::config {
namespace {

icom::Pattern pattern_of(PortKind kind) {
  switch (kind) {
    case PortKind::publisher:
    case PortKind::subscriber: return icom::Pattern::pub_sub;
    case PortKind::pusher:
    case PortKind::puller: return icom::Pattern::push_pull;
    case PortKind::requester:
    case PortKind::replier: return icom::Pattern::req_rep;
  }
  return icom::Pattern::pub_sub;
}

// The keys of a [topic:NAME] section: compage's (topic_schema()) and icom's (icom::topic_keys()).
const std::vector<std::string>& topic_keys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> known;
    for (const auto& p : topic_schema()) known.push_back(p.name());
    for (const auto& key : icom::topic_keys()) known.emplace_back(key.key);
    return known;
  }();
  return keys;
}

std::string describe(const TopicUse& u) {
  return fmt::format("{} '{}' of [{}] ({})", to_string(u.kind), u.port, u.section, u.where);
}

std::string in_where(const Placement& at) {
  std::string where =
      at.process.empty() ? std::string("the main process") : fmt::format("process '{}'", at.process);
  if (!at.host.empty()) where += fmt::format(" on host '{}'", at.host);
  return where;
}

}  // namespace

void Validator::read_topic(const Section& section) {
  const std::string name = section.name.substr(section.name.find(':') + 1);
  if (!is_topic_name(name)) {
    error(fmt::format("{}: [{}] '{}' is not a topic name (letters, digits, '/', '_', '-', '.')",
                      where(section), section.name, name));
    return;
  }
  TopicSection& topic = topic_sections_[name];
  topic.line = section.line;
  topic.config.name = name;
  topic.config.options.name = name;
  topic.config.origin = {file_, section.line};
  for (const auto& s : section.settings) read_topic_key(section, s, topic);
}

void Validator::read_topic_key(const Section& section, const Setting& s, TopicSection& topic) {
  if (s.key == topic_schema().front().name()) {  // external
    if (const auto v = parse(section, s, topic_schema().front())) topic.config.external = std::get<bool>(*v);
    return;
  }
  const auto& known = topic_keys();
  if (std::find(known.begin(), known.end(), s.key) == known.end()) {
    error(fmt::format("{}: [{}] unknown key '{}'{}; topic keys: {}", where(s), section.name, s.key,
                      detail::did_you_mean(s.key, known), detail::join(known, ", ")));
    return;
  }
  try {
    // The key alone, on the defaults, first: a value out of range is reported at its own
    // line (TopicOptions::validate() in check_topics() only knows the section).
    icom::TopicOptions alone;
    alone.name = topic.config.name;
    icom::set_option(alone, s.key, s.value);
    alone.validate();
    icom::set_option(topic.config.options, s.key, s.value);
    if (s.key == "transport") topic.transport_line = s.line;
    if (s.key == "policy") topic.policy_line = s.line;
  } catch (const icom::Error& e) {
    error(fmt::format("{}: [{}] {}: {}", where(s), section.name, s.key, e.what()));
  }
}

// One pattern, one message type, a writer for every reader (and a replier for a requester)
// unless the topic is external.
void Validator::check_topic_uses(const std::string& name, const std::vector<TopicUse>& uses,
                                 const TopicConfig& topic, const std::string& section_text) {
  for (const auto& u : uses) {
    if (pattern_of(u.kind) != pattern_of(uses.front().kind)) {
      error(fmt::format("{}: mixes patterns: {} and {}", section_text, describe(uses.front()), describe(u)));
      return;
    }
  }
  for (const auto& u : uses) {
    if (u.type != uses.front().type) {
      error(fmt::format("{}: carries two message types: '{}' from {} and '{}' from {}", section_text,
                        uses.front().type, describe(uses.front()), u.type, describe(u)));
      return;
    }
  }
  const bool has_writer =
      std::any_of(uses.begin(), uses.end(), [](const TopicUse& u) { return is_output(u.kind); });
  const bool has_reader =
      std::any_of(uses.begin(), uses.end(), [](const TopicUse& u) { return !is_output(u.kind); });
  if (!has_writer && !topic.external) {
    const auto& reader =
        *std::find_if(uses.begin(), uses.end(), [](const TopicUse& u) { return !is_output(u.kind); });
    error(
        fmt::format("{}: {} has no {} in this system; if another process provides it, add "
                    "[topic:{}] with external = true",
                    section_text, describe(reader),
                    reader.kind == PortKind::replier ? "requester" : "publisher or pusher", name));
  }
  if (uses.front().kind == PortKind::requester && !has_reader && !topic.external) {
    error(
        fmt::format("{}: {} has no replier in this system; if another process replies, add "
                    "[topic:{}] with external = true",
                    section_text, describe(uses.front()), name));
  }
}

// A request is not "the latest state": overwriting a queued one would make its requester time
// out for nothing. Requests of REQ-REP topics wait for room instead.
void Validator::check_topic_policy(const std::string& name, TopicConfig& topic) {
  if (topic.options.pattern != icom::Pattern::req_rep) return;
  const auto section = topic_sections_.find(name);
  if (section != topic_sections_.end() && section->second.policy_line > 0 &&
      topic.options.policy == icom::Policy::keep_latest) {
    error(
        fmt::format("{}:{}: [topic:{}] policy = keep_latest would drop queued requests of this REQ-REP "
                    "topic; use policy = block (the default for REQ-REP)",
                    file_, section->second.policy_line, name));
  }
  topic.options.policy = icom::Policy::block;
}

// Every topic: one pattern, one message type, a writer for every reader, a transport that
// can reach all its endpoints.
void Validator::check_topics(SystemConfig& config) {
  for (const auto& [name, uses] : topic_uses_) {
    TopicConfig topic;
    if (const auto it = topic_sections_.find(name); it != topic_sections_.end()) {
      topic = it->second.config;
    } else {
      topic.name = name;
      topic.options.name = name;
      topic.origin = {file_, 0};
    }
    const std::string section_text = topic_sections_.count(name) != 0
                                         ? fmt::format("[topic:{}] ({}:{})", name, file_, topic.origin.line)
                                         : fmt::format("topic '{}'", name);
    check_topic_uses(name, uses, topic, section_text);
    resolve_transport(topic, uses, section_text, config);
    if (topic.options.transport == icom::Transport::inproc && topic.external) {
      error(
          fmt::format("{}: transport = inproc cannot reach endpoints outside this process (external = true); "
                      "use shm or auto",
                      section_text));
    }
    topic.options.pattern = pattern_of(uses.front().kind);
    check_topic_policy(name, topic);
    try {
      topic.options.validate();
    } catch (const icom::Error& e) {
      error(fmt::format("{}: {}", section_text, e.what()));
    }
    config.topics.push_back(std::move(topic));
  }
  check_unused_topic_sections();
}

void Validator::check_unused_topic_sections() {
  for (const auto& [name, section] : topic_sections_) {
    if (topic_uses_.count(name) != 0 || disabled_topic_uses_.count(name) != 0) continue;
    std::vector<std::string> used;
    for (const auto& [topic_name, uses] : topic_uses_) used.push_back(topic_name);
    error(fmt::format("{}:{}: [topic:{}] no port is wired to this topic{}", file_, section.line, name,
                      detail::did_you_mean(name, used)));
  }
}

// ---- transport resolution ---------------------------------------------------------------

void Validator::cannot_connect(const TopicConfig& topic, const TopicEnds& ends, const TopicEnd& a,
                               const TopicEnd& b, const std::string& why, const std::string& use) {
  error(fmt::format(
      "{} transport = {} cannot connect instance '{}' ({} '{}', in {}) and instance '{}' ({} '{}', "
      "in {}): {}; use {}",
      ends.at_transport, icom::to_string(topic.options.transport), a.at->instance, to_string(a.use->kind),
      a.use->port, in_where(*a.at), b.at->instance, to_string(b.use->kind), b.use->port, in_where(*b.at), why,
      use));
}

// The local transport of the endpoints on one host: several processes need shm.
icom::Transport Validator::local_transport(const TopicConfig& topic, const TopicEnds& ends,
                                           const std::string& host, bool report) {
  const TopicEnd* first = nullptr;
  for (const auto& e : ends.all) {
    if (e.at->host != host) continue;
    if (first == nullptr) {
      first = &e;
    } else if (e.at->process != first->at->process) {
      if (topic.options.transport == icom::Transport::inproc && !topic.external && report) {
        cannot_connect(topic, ends, *first, e, "they run in different processes", "shm or auto");
      }
      return icom::Transport::shm;
    }
  }
  return topic.external ? icom::Transport::shm : icom::Transport::inproc;
}

// Endpoints on several hosts: DDS, or (PUB-SUB whose writers are all on one host, under
// `auto`) zero copy on the writers' host bridged to DDS for the readers elsewhere.
void Validator::resolve_across_hosts(TopicConfig& topic, const std::vector<TopicUse>& uses,
                                     const TopicEnds& ends) {
  const icom::Transport requested = topic.options.transport;
  if (requested == icom::Transport::inproc || requested == icom::Transport::shm) {
    const TopicEnd& a = ends.all.front();
    const TopicEnd& b = *std::find_if(ends.all.begin(), ends.all.end(),
                                      [&](const TopicEnd& e) { return e.at->host != a.at->host; });
    cannot_connect(topic, ends, a, b, "they run on different hosts", "dds or auto");
  }
  const std::string* writers = ends.writer_hosts.size() == 1 ? &*ends.writer_hosts.begin() : nullptr;
  const bool bridge = requested == icom::Transport::automatic &&
                      pattern_of(uses.front().kind) == icom::Pattern::pub_sub && writers != nullptr &&
                      std::any_of(ends.all.begin(), ends.all.end(), [&](const TopicEnd& e) {
                        return !is_output(e.use->kind) && e.at->host == *writers;
                      });
  for (const auto& host : ends.hosts) topic.host_transports[host] = icom::Transport::dds;
  if (bridge) {
    topic.host_transports[*writers] = local_transport(topic, ends, *writers, false);
    topic.bridge_dds = true;
  }
  if (requested == icom::Transport::automatic) topic.options.transport = icom::Transport::dds;
}

// `auto` from the placement of the endpoints: one process inproc, several shm, several hosts
// DDS or bridged. An explicit transport that cannot reach every endpoint is an error naming
// two endpoints it cannot connect.
void Validator::resolve_transport(TopicConfig& topic, const std::vector<TopicUse>& uses,
                                  const std::string& section_text, const SystemConfig& config) {
  TopicEnds ends;
  for (const auto& u : uses) {
    for (const auto& at : u.placed) {
      ends.all.push_back({&u, &at});
      ends.hosts.insert(at.host);
      if (is_output(u.kind)) ends.writer_hosts.insert(at.host);
    }
  }
  if (ends.all.empty()) return;
  const auto section = topic_sections_.find(topic.name);
  ends.at_transport =
      section != topic_sections_.end() && section->second.transport_line > 0
          ? fmt::format("{}:{}: [topic:{}]", file_, section->second.transport_line, topic.name)
          : section_text;
  if (ends.hosts.size() <= 1) {
    const std::string& host = *ends.hosts.begin();
    const icom::Transport local = local_transport(topic, ends, host, true);
    if (topic.options.transport == icom::Transport::automatic) topic.options.transport = local;
    if (!host.empty()) topic.host_transports[host] = topic.options.transport;
  } else {
    resolve_across_hosts(topic, uses, ends);
  }
  select_host_transport(topic, config);
}

// TopicConfig::options as the endpoints of the selected host use it (the first host with an
// endpoint when the selected one has none).
void Validator::select_host_transport(TopicConfig& topic, const SystemConfig& config) {
  if (topic.host_transports.empty()) return;
  if (const auto here = topic.host_transports.find(config.host); here != topic.host_transports.end()) {
    topic.options.transport = here->second;
    return;
  }
  for (const auto& h : config.hosts) {
    if (const auto it = topic.host_transports.find(h.name); it != topic.host_transports.end()) {
      topic.options.transport = it->second;
      return;
    }
  }
}

}  // namespace compage::config
