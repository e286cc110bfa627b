#pragma once
/// @file descriptor.hpp
/// @brief The plain C descriptor a plugin exports for each of its components.
///
/// This is the whole binary contract between compage and a plugin: a struct of C types whose
/// first two fields never move, so compage can read the ABI version of any plugin, even one
/// built against another release, and refuse it with a clear message.

#include <cstdint>

/// Bumped whenever the descriptor, Component, Context or any type they expose changes
/// incompatibly. A test may define it to build a deliberately mismatched plugin.
#ifndef COMPAGE_ABI_VERSION
#define COMPAGE_ABI_VERSION 2
#endif

extern "C" {

/// @brief What a plugin tells compage about one component.
struct compage_component_descriptor {
  std::uint32_t abi_version;      ///< COMPAGE_ABI_VERSION the plugin was built with
  std::uint32_t descriptor_size;  ///< sizeof(compage_component_descriptor) in the plugin
  const char* name;               ///< component name, unique among all loaded plugins
  const char* summary;            ///< one line for `compage list`
  int periodic;                   ///< 1: step() is called at a rate; 0: run() is free-running
  double default_rate_hz;         ///< periodic components: default rate, 0 = must be configured
  const void* (*schema)();        ///< returns const compage::Schema*
  const void* (*ports)();         ///< returns const compage::Ports*
  void* (*create)(void* context);  ///< compage::Context* -> new compage::Component*
  void (*destroy)(void* component);
};

/// @brief Called by the registration macro when a plugin is loaded (implemented in libcompage).
void compage_register_component(const compage_component_descriptor* descriptor);
}
