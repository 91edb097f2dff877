// App: plugin bookkeeping (see app.hpp).
#include "ecs/app.hpp"

#include <algorithm>
#include <cmath>

namespace simhuman::ecs {

App::App(Scheduler::Options options) : owned_(std::make_unique<World>()), world_(owned_.get()), scheduler_(options) {}

App::App(World& world, Scheduler::Options options) : world_(&world), scheduler_(options) {}

App& App::add_plugin(std::shared_ptr<Plugin> plugin) {
  if (!plugin) throw Error("add_plugin: no plugin");
  const std::string name = plugin->name();
  if (name.empty()) throw Error("add_plugin: a plugin needs a name");
  if (has_plugin(name)) throw Error("plugin '" + name + "' is already added");
  std::vector<std::string> missing;
  for (const std::string& d : plugin->dependencies())
    if (!has_plugin(d)) missing.push_back(d);
  if (!missing.empty()) {
    std::string list;
    for (const auto& m : missing) list += (list.empty() ? "'" : ", '") + m + "'";
    throw Error("plugin '" + name + "' needs " + list + " added first");
  }
  const std::vector<std::string> before = scheduler_.systems();
  auto added = [&] {
    std::vector<std::string> out;
    for (const std::string& s : scheduler_.systems())
      if (std::find(before.begin(), before.end(), s) == before.end()) out.push_back(s);
    return out;
  };
  try {
    plugin->build(*this);
  } catch (...) {
    for (const std::string& s : added()) scheduler_.remove(s);
    throw;
  }
  plugins_.push_back({std::move(plugin), added()});
  return *this;
}

App& App::add_plugins(const std::vector<std::shared_ptr<Plugin>>& plugins) {
  for (const auto& p : plugins) add_plugin(p);
  return *this;
}

bool App::remove_plugin(const std::string& name) {
  auto it = std::find_if(plugins_.begin(), plugins_.end(), [&](const Entry& e) { return e.plugin->name() == name; });
  if (it == plugins_.end()) return false;
  for (const Entry& e : plugins_)
    for (const std::string& d : e.plugin->dependencies())
      if (d == name && e.plugin->name() != name)
        throw Error("cannot remove plugin '" + name + "': plugin '" + e.plugin->name() + "' needs it");
  for (const std::string& s : it->systems) scheduler_.remove(s);
  plugins_.erase(it);
  return true;
}

App& App::replace_plugin(const std::string& name, std::shared_ptr<Plugin> plugin) {
  auto it = std::find_if(plugins_.begin(), plugins_.end(), [&](const Entry& e) { return e.plugin->name() == name; });
  if (it == plugins_.end()) throw Error("replace_plugin: no plugin named '" + name + "'");
  if (!plugin) throw Error("replace_plugin: no plugin");
  // Take the old one's systems out directly: plugins that depend on the name are
  // satisfied again once the replacement (of the same name) is in.
  const std::size_t at = static_cast<std::size_t>(it - plugins_.begin());
  Entry old = std::move(*it);
  for (const std::string& s : old.systems) scheduler_.remove(s);
  plugins_.erase(it);
  try {
    add_plugin(std::move(plugin));
  } catch (...) {
    // Put the old one back as it was.
    old.plugin->build(*this);
    plugins_.insert(plugins_.begin() + static_cast<std::ptrdiff_t>(at), std::move(old));
    throw;
  }
  // Keep the replacement where the old one was in the list.
  Entry repl = std::move(plugins_.back());
  plugins_.pop_back();
  plugins_.insert(plugins_.begin() + static_cast<std::ptrdiff_t>(at), std::move(repl));
  return *this;
}

bool App::has_plugin(const std::string& name) const { return plugin(name) != nullptr; }

Plugin* App::plugin(const std::string& name) const {
  for (const Entry& e : plugins_)
    if (e.plugin->name() == name) return e.plugin.get();
  return nullptr;
}

std::vector<std::string> App::plugins() const {
  std::vector<std::string> out;
  for (const Entry& e : plugins_) out.push_back(e.plugin->name());
  return out;
}

std::vector<std::string> App::systems_of(const std::string& plugin) const {
  for (const Entry& e : plugins_)
    if (e.plugin->name() == plugin) return e.systems;
  throw Error("no plugin named '" + plugin + "'");
}

void App::run_for(double seconds) {
  if (!(seconds >= 0) || !std::isfinite(seconds)) throw Error("run_for: seconds must be finite and >= 0");
  const double dt = scheduler_.options().fixed_dt;
  const auto steps = static_cast<long long>(std::llround(seconds / dt));
  for (long long i = 0; i < steps; ++i) scheduler_.frame(*world_, dt);
}

}  // namespace simhuman::ecs
