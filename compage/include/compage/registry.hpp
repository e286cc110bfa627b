#pragma once
/// @file registry.hpp
/// @brief Finding and loading component plugins.

#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "compage/descriptor.hpp"
#include "compage/parameter.hpp"
#include "compage/port.hpp"

namespace compage {

/// @brief A component known to the registry.
struct ComponentInfo {
  std::string name;
  std::string summary;
  std::filesystem::path plugin;  ///< the .so it came from (empty: linked into the program)
  bool periodic = false;
  double default_rate_hz = 0;
  const Schema* schema = nullptr;
  const Ports* ports = nullptr;
  const compage_component_descriptor* descriptor = nullptr;
};

/// @brief A plugin file that could not be loaded, and why.
struct PluginFailure {
  std::filesystem::path file;
  std::string message;
};

/// @brief Result of scanning a search path.
struct ScanReport {
  std::vector<std::filesystem::path> loaded;
  std::vector<PluginFailure> failures;
};

/// @brief The plugin search path, in order: `extra` (from --plugin-path), then
/// `COMPAGE_PLUGIN_PATH` (colon-separated), then `<dir of the executable>/../lib/compage` (the
/// build tree and an installed prefix alike), then the configured install directory.
std::vector<std::filesystem::path> default_plugin_search_path(
    const std::vector<std::filesystem::path>& extra = {});

/// @brief Every component of this process: those linked in, and those of loaded plugins.
///
/// Plugins are opened with dlopen(RTLD_NOW | RTLD_LOCAL) and never closed, so component
/// code stays valid for the life of the process.
/// Thread-safety: all members are thread-safe.
class ComponentRegistry {
 public:
  /// The process-wide registry (plugins register into it while they are loaded).
  static ComponentRegistry& global();

  /// @brief Loads one plugin file.
  /// @throws Error naming the file: not found, dlopen failure (e.g. an undefined symbol),
  /// another ABI version, no component inside, or a component name already taken.
  void load(const std::filesystem::path& file);

  /// @brief Loads every `*.so` in the directories, earlier directories shadowing files of the
  /// same name in later ones. Failures are collected, not thrown.
  ScanReport scan(const std::vector<std::filesystem::path>& directories);

  /// @brief Like scan(), but a plugin is only opened when one of its components is first
  /// asked for (find()): the component names are read from each file's exported
  /// `compage_component_<name>` symbols, without loading it. A process that runs two demo
  /// components does not pay for loading a plugin that links OpenCV. Files whose symbols cannot
  /// be read, that export none, or that declare a name another file declares too, are loaded at
  /// once, as scan() would, so their errors are reported the same way.
  ScanReport index(const std::vector<std::filesystem::path>& directories);

  /// nullptr when unknown (or when the plugin that declares it fails to load: see failures()).
  /// Opens the plugin of an indexed component on first use.
  const ComponentInfo* find(std::string_view name) const;
  /// Every component; indexed plugins are loaded first.
  std::vector<ComponentInfo> components() const;
  /// Names of every component, indexed ones included (without loading them).
  std::vector<std::string> names() const;
  /// Failures of the last scan (to explain an unknown component).
  std::vector<PluginFailure> failures() const;
  /// The directories the last scan() or index() searched (to explain an unknown component);
  /// empty when plugins were only load()ed by file.
  std::vector<std::filesystem::path> search_path() const;

  /// Called by compage_register_component(); public for that reason only.
  void add(const compage_component_descriptor* descriptor);

 private:
  ComponentRegistry() = default;
  mutable std::recursive_mutex mutex_;
  std::vector<std::unique_ptr<ComponentInfo>> components_;
  std::vector<std::filesystem::path> loaded_files_;
  std::map<std::filesystem::path, std::string> refused_;  // opened, but refused: why
  mutable std::vector<PluginFailure> failures_;
  std::vector<std::filesystem::path> searched_;
  std::map<std::string, std::filesystem::path, std::less<>> indexed_;  // not loaded yet: name -> file
  void load_indexed(std::string_view name);
  const ComponentInfo* find_loaded(std::string_view name) const;
  void load_all(const std::vector<std::filesystem::path>& files, ScanReport& report);  // failures collected
  // Set while a plugin is being opened: where its registrations come from, and what failed.
  std::filesystem::path loading_;
  std::vector<std::string> loading_errors_;
  std::size_t loading_count_ = 0;
};

}  // namespace compage
