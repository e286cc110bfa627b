#include "compage/registry.hpp"

#include "elf_symbols.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <set>
#include <system_error>

#include <fmt/format.h>

#include "compage/error.hpp"

#ifndef COMPAGE_INSTALL_PLUGIN_DIR
#define COMPAGE_INSTALL_PLUGIN_DIR "/usr/local/lib/compage"
#endif
#ifndef COMPAGE_RELATIVE_PLUGIN_DIR
#define COMPAGE_RELATIVE_PLUGIN_DIR "lib/compage"
#endif

namespace fs = std::filesystem;

extern "C" void compage_register_component(const compage_component_descriptor* descriptor) {
  compage::ComponentRegistry::global().add(descriptor);
}

namespace compage {
namespace {

bool is_identifier(const char* name) {
  if (name == nullptr || *name == '\0') return false;
  for (const char* p = name; *p != '\0'; ++p) {
    const auto c = static_cast<unsigned char>(*p);
    if (std::isalnum(c) == 0 && c != '_') return false;
  }
  return true;
}

fs::path executable_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path{} : exe.parent_path();
}

void append_unique(std::vector<fs::path>& paths, const fs::path& p) {
  if (p.empty()) return;
  const fs::path normal = p.lexically_normal();
  if (std::find(paths.begin(), paths.end(), normal) == paths.end()) paths.push_back(normal);
}

}  // namespace

std::vector<fs::path> default_plugin_search_path(const std::vector<fs::path>& extra) {
  std::vector<fs::path> out;
  for (const auto& p : extra) append_unique(out, p);
  if (const char* env = std::getenv("COMPAGE_PLUGIN_PATH"); env != nullptr) {
    std::string_view rest(env);
    while (!rest.empty()) {
      const auto colon = rest.find(':');
      append_unique(out, fs::path(rest.substr(0, colon)));
      if (colon == std::string_view::npos) break;
      rest.remove_prefix(colon + 1);
    }
  }
  if (const fs::path dir = executable_dir(); !dir.empty()) {
    append_unique(out, dir / ".." / COMPAGE_RELATIVE_PLUGIN_DIR);
    append_unique(out, dir / ".." / "lib" / "compage");
  }
  append_unique(out, fs::path(COMPAGE_INSTALL_PLUGIN_DIR));
  return out;
}

ComponentRegistry& ComponentRegistry::global() {
  static ComponentRegistry* registry = new ComponentRegistry();  // never destroyed: plugins
  return *registry;                                              // outlive static destructors
}

void ComponentRegistry::add(const compage_component_descriptor* d) {
  const std::scoped_lock lock(mutex_);
  if (d == nullptr) {
    loading_errors_.push_back("registered a null descriptor");
    return;
  }
  if (d->abi_version != COMPAGE_ABI_VERSION) {
    loading_errors_.push_back(fmt::format(
        "built against compage ABI version {}, but this compage has ABI version {}; rebuild the plugin",
        d->abi_version, COMPAGE_ABI_VERSION));
    return;
  }
  if (d->descriptor_size != sizeof(compage_component_descriptor)) {
    loading_errors_.push_back(fmt::format("descriptor size {} differs from {}; rebuild the plugin",
                                          d->descriptor_size, sizeof(compage_component_descriptor)));
    return;
  }
  if (!is_identifier(d->name)) {
    loading_errors_.push_back(fmt::format("component name '{}' is not an identifier (letters, digits, _)",
                                          d->name == nullptr ? "" : d->name));
    return;
  }
  if (d->schema == nullptr || d->ports == nullptr || d->create == nullptr || d->destroy == nullptr) {
    loading_errors_.push_back(fmt::format("component '{}' has an incomplete descriptor", d->name));
    return;
  }
  for (const auto& existing : components_) {
    if (existing->name == d->name) {
      loading_errors_.push_back(
          fmt::format("component '{}' is already provided by {}", d->name,
                      existing->plugin.empty() ? std::string("this program") : existing->plugin.string()));
      return;
    }
  }
  const auto* ports = static_cast<const Ports*>(d->ports());
  for (std::size_t i = 0; i < ports->size(); ++i) {
    const Port& port = (*ports)[i];
    if (!is_identifier(port.name.c_str())) {
      loading_errors_.push_back(
          fmt::format("component '{}': port name '{}' is not an identifier", d->name, port.name));
      return;
    }
    for (std::size_t j = 0; j < i; ++j) {
      if ((*ports)[j].name == port.name) {
        loading_errors_.push_back(fmt::format("component '{}' declares port '{}' twice", d->name, port.name));
        return;
      }
    }
  }
  auto info = std::make_unique<ComponentInfo>();
  info->name = d->name;
  info->summary = d->summary == nullptr ? "" : d->summary;
  info->plugin = loading_;
  info->periodic = d->periodic != 0;
  info->default_rate_hz = d->default_rate_hz;
  info->schema = static_cast<const Schema*>(d->schema());
  info->ports = ports;
  info->descriptor = d;
  components_.push_back(std::move(info));
  ++loading_count_;
}

void ComponentRegistry::load(const fs::path& file) {
  const std::scoped_lock lock(mutex_);
  std::error_code ec;
  if (!fs::exists(file, ec)) throw Error(fmt::format("{}: plugin file not found", file.string()));
  if (!fs::is_regular_file(file, ec)) throw Error(fmt::format("{}: not a regular file", file.string()));
  const fs::path canonical = fs::canonical(file, ec);
  const fs::path key = ec ? file : canonical;
  // A file is opened once per process: a refused one stays refused, with the same message.
  if (const auto refused = refused_.find(key); refused != refused_.end()) throw Error(refused->second);
  if (std::find(loaded_files_.begin(), loaded_files_.end(), key) != loaded_files_.end()) return;

  if (const std::string why = detail::unloadable_reason(key); !why.empty()) {
    const std::string message = fmt::format("{}: cannot load plugin: {}", file.string(), why);
    refused_[key] = message;
    throw Error(message);
  }
  loading_ = key;
  loading_errors_.clear();
  loading_count_ = 0;
  dlerror();
  void* handle = dlopen(key.c_str(), RTLD_NOW | RTLD_LOCAL);
  loading_.clear();
  if (handle == nullptr) {
    const char* why = dlerror();
    throw Error(fmt::format("{}: cannot load plugin: {}", file.string(),
                            why == nullptr ? "unknown dlopen error" : why));
  }
  loaded_files_.push_back(key);  // never dlclose: component code must stay mapped
  if (!loading_errors_.empty()) {
    std::string message = fmt::format("{}: plugin refused:", file.string());
    for (const auto& e : loading_errors_) message += "\n  " + e;
    refused_[key] = message;
    throw Error(message);
  }
  if (loading_count_ == 0) {
    const std::string message = fmt::format(
        "{}: holds no compage component (no COMPAGE_COMPONENT registration ran; "
        "is it a compage plugin, and was it loaded before under another path?)",
        file.string());
    refused_[key] = message;
    throw Error(message);
  }
}

namespace {
// The `*.so` files of `directories`, each directory's in name order; a file name found in an
// earlier directory shadows the same name in later ones.
std::vector<fs::path> plugin_files(const std::vector<fs::path>& directories) {
  std::vector<fs::path> out;
  std::set<std::string> seen_names;
  for (const auto& dir : directories) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      if (entry.path().extension() == ".so" && entry.is_regular_file(ec)) files.push_back(entry.path());
    }
    std::sort(files.begin(), files.end());
    for (auto& file : files) {
      if (seen_names.insert(file.filename().string()).second) out.push_back(std::move(file));
    }
  }
  return out;
}
}  // namespace

void ComponentRegistry::load_all(const std::vector<fs::path>& files, ScanReport& report) {
  for (const auto& file : files) {
    try {
      load(file);
      report.loaded.push_back(file);
    } catch (const Error& e) {
      report.failures.push_back({file, e.what()});
    }
  }
}

ScanReport ComponentRegistry::scan(const std::vector<fs::path>& directories) {
  const std::scoped_lock lock(mutex_);
  ScanReport report;
  load_all(plugin_files(directories), report);
  failures_ = report.failures;
  searched_ = directories;
  return report;
}

ScanReport ComponentRegistry::index(const std::vector<fs::path>& directories) {
  const std::scoped_lock lock(mutex_);
  ScanReport report;
  std::vector<fs::path> eager;
  std::map<std::string, fs::path> declared;  // name -> first file, to spot duplicates
  std::vector<std::pair<std::string, fs::path>> lazy;
  for (const auto& file : plugin_files(directories)) {
    const auto names = detail::exported_symbols(file, "compage_component_");
    if (!names || names->empty()) {
      eager.push_back(file);
      continue;
    }
    bool clash = false;
    for (const auto& name : *names) {
      const auto [it, fresh] = declared.emplace(name, file);
      if (!fresh || find_loaded(name) != nullptr) {
        clash = true;
        if (!fresh) eager.push_back(it->second);
      }
    }
    if (clash) {
      eager.push_back(file);
      continue;
    }
    for (const auto& name : *names) lazy.emplace_back(name, file);
  }
  for (const auto& [name, file] : lazy) {
    if (std::find(eager.begin(), eager.end(), file) == eager.end()) indexed_.emplace(name, file);
  }
  std::sort(eager.begin(), eager.end());
  eager.erase(std::unique(eager.begin(), eager.end()), eager.end());
  load_all(eager, report);
  failures_ = report.failures;
  searched_ = directories;
  return report;
}

const ComponentInfo* ComponentRegistry::find_loaded(std::string_view name) const {
  for (const auto& c : components_) {
    if (c->name == name) return c.get();
  }
  return nullptr;
}

// Opens the plugin that declares `name` (and so every component of it). A failure is kept in
// failures() and refused for good: the caller sees an unknown component and the reason.
void ComponentRegistry::load_indexed(std::string_view name) {
  const auto it = indexed_.find(name);
  if (it == indexed_.end()) return;
  const fs::path file = it->second;
  std::erase_if(indexed_, [&](const auto& entry) { return entry.second == file; });
  try {
    load(file);
  } catch (const Error& e) {
    failures_.push_back({file, e.what()});
  }
}

const ComponentInfo* ComponentRegistry::find(std::string_view name) const {
  const std::scoped_lock lock(mutex_);
  if (const auto* loaded = find_loaded(name)) return loaded;
  if (indexed_.find(name) == indexed_.end()) return nullptr;
  // Loading on first use fills a cache; what the registry answers does not change.
  const_cast<ComponentRegistry*>(this)->load_indexed(name);
  return find_loaded(name);
}

std::vector<ComponentInfo> ComponentRegistry::components() const {
  const std::scoped_lock lock(mutex_);
  while (!indexed_.empty()) const_cast<ComponentRegistry*>(this)->load_indexed(indexed_.begin()->first);
  std::vector<ComponentInfo> out;
  for (const auto& c : components_) out.push_back(*c);
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  return out;
}

std::vector<std::string> ComponentRegistry::names() const {
  const std::scoped_lock lock(mutex_);
  std::vector<std::string> out;
  for (const auto& c : components_) out.push_back(c->name);
  for (const auto& [name, file] : indexed_) out.push_back(name);
  return out;
}

std::vector<PluginFailure> ComponentRegistry::failures() const {
  const std::scoped_lock lock(mutex_);
  return failures_;
}

std::vector<fs::path> ComponentRegistry::search_path() const {
  const std::scoped_lock lock(mutex_);
  return searched_;
}

}  // namespace compage
