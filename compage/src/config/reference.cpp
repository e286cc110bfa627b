// The generated reference: Markdown tables of schemas (`compage reference`,
// docs/configuration.md) and the documented default section of a component (`compage config`).

#include <fmt/format.h>

#include <span>
#include <string>

#include "compage/config.hpp"
#include "icom/topic_options.hpp"
#include "ini_document.hpp"

namespace compage {

std::string markdown_table(const Schema& schema) {
  std::string out = "| key | type | default | description |\n|---|---|---|---|\n";
  for (const auto& p : schema) {
    const std::string value = format_value(p.default_value());
    out += fmt::format("| `{}` | {} | {} | {} |\n", p.name(), p.constraint_summary(),
                       value.empty() ? std::string("(empty)") : "`" + value + "`", p.description());
  }
  return out;
}

namespace {

constexpr std::size_t comment_width = 100;

// Comment lines of a default section, wrapped so that every line stays well below the
// longest line the .ini reader accepts: the section must read back as printed. Appends only
// (no temporaries assigned back): GCC 12 at -O3 reports a false -Wrestrict for `line = ";"`
// after `out += line + "\n"`.
class CommentWriter {
 public:
  void word(std::string_view word) {
    if (!line_empty() && line_.size() + 1 + word.size() > comment_width) flush();
    while (word.size() + 2 > comment_width) {  // a single word longer than a line: split it
      if (!line_empty()) flush();
      line_.append(" ").append(word.substr(0, comment_width - 2));
      word.remove_prefix(comment_width - 2);
      flush();
    }
    if (!word.empty()) line_.append(" ").append(word);
  }
  std::string finish() {
    if (!line_empty() || out_.empty()) flush();
    return std::move(out_);
  }

 private:
  bool line_empty() const { return line_.size() <= 1; }
  void flush() {
    out_.append(line_).append("\n");
    line_.resize(1);  // ";"
  }
  std::string out_;
  std::string line_ = ";";
};

std::string comment(std::string_view text) {
  CommentWriter writer;
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find(' ', begin);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view word = text.substr(begin, end - begin);
    begin = end + 1;
    if (!word.empty()) writer.word(word);
  }
  return writer.finish();
}

void describe(std::string& out, const Parameter& p, bool commented) {
  out += comment(fmt::format("{} ({})", p.description(), p.constraint_summary()));
  const std::string value = format_value(p.default_value());
  out += fmt::format("{}{} ={}{}\n", commented ? ";" : "", p.name(), value.empty() ? "" : " ", value);
}

// The default instance name is shortened where `[component:instance]` would be longer than
// the longest section name the reader accepts: the section must read back as printed.
std::string default_instance_name(const ComponentInfo& component, const std::string& instance) {
  std::string name = instance.empty() ? component.name : instance;
  if (instance.empty() && component.name.size() * 2 + 1 > detail::max_ini_name &&
      component.name.size() + 2 <= detail::max_ini_name) {
    name.resize(detail::max_ini_name - component.name.size() - 1);
  }
  return name;
}

void describe_rate(std::string& out, const ComponentInfo& component) {
  if (!component.periodic) return;
  if (component.default_rate_hz > 0) {
    out += fmt::format("; loop rate in Hz (or set period); default {}\n", component.default_rate_hz);
    out += fmt::format("rate_hz = {}\n", format_value(component.default_rate_hz));
  } else {
    out += "; loop rate in Hz (or set period = 10ms); required\n";
    out += "rate_hz = 10\n";
  }
}

void describe_ports(std::string& out, const ComponentInfo& component, const std::string& instance) {
  if (!component.ports->empty())
    out += "\n; ports (outputs default to the topic INSTANCE/PORT; inputs must be wired)\n";
  for (const auto& port : *component.ports) {
    out += comment(fmt::format("{} of {}{}{}", to_string(port.kind), port.type,
                               port.description.empty() ? "" : ": ", port.description));
    if (is_output(port.kind)) {
      out +=
          fmt::format("out.{} = {}/{}\n", port.name, instance.empty() ? component.name : instance, port.name);
    } else {
      out += fmt::format(";in.{} = TOPIC\n", port.name);
    }
  }
}

// icom's keys of one section (icom::topic_keys(), icom::dds_keys()) as a table: icom parses and
// checks them, compage only lists and forwards them.
template <class Target>
std::string key_table(std::span<const icom::OptionKey<Target>> keys) {
  std::string out = "| key | meaning |\n|---|---|\n";
  for (const auto& key : keys) out += fmt::format("| `{}` | {} |\n", key.key, key.doc);
  return out;
}

}  // namespace

std::string builtin_reference() {
  std::string out;
  out += fmt::format("### [system]\n\n{}\n", markdown_table(system_schema()));
  out += fmt::format("### Every instance section `[component:instance]`\n\n{}\n",
                     markdown_table(builtin_instance_schema()));
  out += fmt::format("### Periodic instances only\n\n{}\n", markdown_table(periodic_schema()));
  out +=
      "### Ports of an instance\n\n| key | value |\n|---|---|\n"
      "| `out.PORT` | topic of an output port (publisher, pusher, requester); default `INSTANCE/PORT` |\n"
      "| `in.PORT` | topic of an input port (subscriber, puller, replier); required |\n"
      "| `wait.PORT` | the endpoint's wait strategy: block, spin_then_block, busy_poll |\n\n";
  out += fmt::format("### [topic:NAME]\n\n{}\nand icom's topic keys (see icom.md):\n\n{}",
                     markdown_table(topic_schema()), key_table(icom::topic_keys()));
  out += fmt::format(
      "\n### [process:NAME]\n\nThe restart policy of a process group (also settable on its instances; see "
      "placement.md).\n\n{}",
      markdown_table(process_schema()));
  out += fmt::format(
      "\n### [host:NAME]\n\nA machine of a multi-host system (`host = NAME` on instances; `compage run FILE "
      "--host NAME` on each machine; see placement.md).\n\n{}",
      markdown_table(host_schema()));
  out += fmt::format("\n### [dds]\n\nicom's DDS settings (icom::set_dds_option; see icom.md):\n\n{}",
                     key_table(icom::dds_keys()));
  return out;
}

std::string default_section(const ComponentInfo& component, const std::string& instance) {
  std::string out;
  out += comment(fmt::format("{} - {}", component.name, component.summary));
  if (!component.plugin.empty()) out += comment(fmt::format("plugin: {}", component.plugin.string()));
  out += fmt::format("; {} component\n", component.periodic ? "periodic" : "free-running");
  out += fmt::format("[{}:{}]\n", component.name, default_instance_name(component, instance));
  describe_rate(out, component);
  describe_ports(out, component, instance);
  if (!component.schema->empty()) out += "\n; parameters\n";
  for (const auto& p : *component.schema) describe(out, p, false);
  out += "\n; built-in keys of every instance (defaults shown)\n";
  for (const auto& p : builtin_instance_schema()) describe(out, p, true);
  return out;
}

}  // namespace compage
