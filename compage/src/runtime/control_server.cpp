#include "control_server.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstring>

#include <fmt/format.h>

#include <icom/error.hpp>

namespace compage::runtime {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

double us(double ns) {
  return ns / 1000.0;
}

void put_text(ControlReply& reply, std::string_view text) {
  reply.size = static_cast<std::uint32_t>(std::min(text.size(), sizeof reply.text));
  std::memcpy(reply.text, text.data(), reply.size);
}

json port_json(const PortStatus& p) {
  const auto& s = p.statistics;
  json out{{"port", p.port},
           {"kind", to_string(p.kind)},
           {"topic", p.topic},
           {"transport", std::string(icom::to_string(p.transport))},
           {"open", p.open},
           {"messages", s.messages},
           {"bytes", s.bytes},
           {"skipped", s.skipped},
           {"dropped", s.dropped},
           {"timeouts", s.timeouts},
           {"would_block", s.would_block}};
  if (s.latency_count > 0) {  // readers over inproc and shm: publish -> receive
    out["latency_count"] = s.latency_count;
    out["latency_p50_us"] = us(static_cast<double>(s.latency_p50_ns));
    out["latency_p99_us"] = us(static_cast<double>(s.latency_p99_ns));
    out["latency_max_us"] = us(static_cast<double>(s.latency_max_ns));
  }
  return out;
}

json loop_json(const LoopStatistics& s) {
  return json{{"iterations", s.iterations},
              {"overruns", s.overruns},
              {"nominal_period_us", us(static_cast<double>(s.nominal_period.count()))},
              {"rate_hz", s.period.mean_ns > 0 ? 1e9 / s.period.mean_ns : 0.0},
              {"period_mean_us", us(s.period.mean_ns)},
              {"jitter_us", us(s.period.stddev_ns)},
              {"execution_p50_us", us(s.execution.p50_ns)},
              {"execution_p99_us", us(s.execution.p99_ns)}};
}

}  // namespace

ControlServer::ControlServer(const SystemConfig& config, std::string process, ProcessReport report)
    : config_(config),
      process_(std::move(process)),
      report_(std::move(report)),
      started_(Clock::now()),
      domain_(icom_domain_name(config.name), icom::Transport::shm, config.dds),
      replier_(domain_.replier<ControlRequest, ControlReply>(
          control_options(config, control_topic(config.host, process_)))) {
  thread_ = std::thread([this] { serve(); });
}

ControlServer::~ControlServer() {
  stop_.store(true);
  replier_.close();
  if (thread_.joinable()) thread_.join();
}

json ControlServer::render() {
  json doc{{"protocol", control_version},
           {"system", config_.name},
           {"host", config_.host},
           {"process", process_label(process_)},
           {"pid", ::getpid()},
           {"launcher", control_launcher()},
           {"uptime_s", std::chrono::duration<double>(Clock::now() - started_).count()}};
  json instances = json::array();
  if (report_.system != nullptr) {
    for (const auto& s : report_.system->status()) {
      json ports = json::array();
      for (const auto& p : s.ports) {
        json port = port_json(p);
        const std::string key = s.name + "/" + p.port;
        if (rates_.contains(key)) {
          port["messages_per_s"] = rates_[key][0];
          port["bytes_per_s"] = rates_[key][1];
        }
        ports.push_back(std::move(port));
      }
      json instance{{"name", s.name},
                    {"component", s.component},
                    {"state", to_string(s.state)},
                    {"loop", loop_json(s.statistics)},
                    {"ports", std::move(ports)}};
      if (!s.error.empty()) instance["error"] = s.error;
      instances.push_back(std::move(instance));
    }
  }
  doc["instances"] = std::move(instances);
  if (report_.groups) doc["groups"] = report_.groups();
  return doc;
}

// Rates over the last complete window of at least a second.
void ControlServer::sample_rates() {
  if (report_.system == nullptr) return;
  const auto now = Clock::now();
  if (now - window_start_ < 1s && !window_counters_.is_null()) return;
  json counters = json::object();
  for (const auto& s : report_.system->status()) {
    for (const auto& p : s.ports)
      counters[s.name + "/" + p.port] = {p.statistics.messages, p.statistics.bytes};
  }
  if (!window_counters_.is_null()) {
    const double seconds = std::chrono::duration<double>(now - window_start_).count();
    json rates = json::object();
    for (const auto& [key, value] : counters.items()) {
      if (!window_counters_.contains(key)) continue;
      const auto& before = window_counters_[key];
      const auto delta = [&](int i) {
        const auto a = before[i].get<std::uint64_t>();
        const auto b = value[i].get<std::uint64_t>();
        return b >= a ? static_cast<double>(b - a) / seconds : 0.0;
      };
      rates[key] = {delta(0), delta(1)};
    }
    rates_ = std::move(rates);
  }
  window_counters_ = std::move(counters);
  window_start_ = now;
}

ControlReply ControlServer::answer(const ControlRequest& request) {
  ControlReply reply;
  reply.token = request.token;
  reply.page = request.page;
  const auto refuse = [&](const std::string& why) {
    reply.code = 1;
    put_text(reply, why);
    return reply;
  };
  if (request.magic != control_magic) return refuse("not a compage control request (bad magic)");
  if (request.version != control_version) {
    return refuse(fmt::format("control protocol version {} is not spoken here (this process speaks {})",
                              request.version, control_version));
  }
  if (request.command != static_cast<std::uint32_t>(ControlCommand::status)) {
    return refuse(fmt::format("unknown control command {}", request.command));
  }
  if (request.page == 0 || request.token != token_ || document_.empty()) {
    document_ = render().dump();
    token_ = request.token;
  }
  const std::size_t pages =
      std::max<std::size_t>(1, (document_.size() + control_page_bytes - 1) / control_page_bytes);
  reply.pages = static_cast<std::uint32_t>(pages);
  if (request.page >= pages)
    return refuse(fmt::format("page {} of a {}-page document does not exist", request.page, pages));
  const std::size_t begin = std::size_t{request.page} * control_page_bytes;
  put_text(reply, std::string_view(document_).substr(begin, control_page_bytes));
  return reply;
}

void ControlServer::serve() {
  while (!stop_.load()) {
    auto request = replier_.receive(100ms);
    sample_rates();
    if (!request) {
      if (request.error().code() == icom::Errc::stopped || request.error().code() == icom::Errc::closed)
        return;
      continue;
    }
    auto loan = replier_.loan_reply();
    if (!loan) continue;  // the requester times out and says so
    **loan = answer(**request);
    (void)replier_.reply(*request, std::move(*loan));
  }
}

}  // namespace compage::runtime
