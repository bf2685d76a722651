#include "aie/host/mission.hpp"

#include <fstream>
#include <sstream>

#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/filesystem.hpp>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include "aie/sdk/params.hpp"
#include "aie/slam_settings/slam_settings.hpp"

#ifndef AIE_SOURCE_CONFIG_DIR
#define AIE_SOURCE_CONFIG_DIR ""
#endif
#ifndef AIE_INSTALL_CONFIG_DIR
#define AIE_INSTALL_CONFIG_DIR ""
#endif

namespace fs = boost::filesystem;
namespace pb = google::protobuf;

namespace aie::host {

namespace {

class Collector : public pb::io::ErrorCollector {
 public:
  explicit Collector(std::string path) : path_(std::move(path)) {}
  void AddError(int line, pb::io::ColumnNumber column, const std::string& message) override {
    errors_ << path_ << ':' << line + 1 << ':' << column + 1 << ": " << message << '\n';
  }
  void AddWarning(int line, pb::io::ColumnNumber column, const std::string& message) override {
    errors_ << path_ << ':' << line + 1 << ':' << column + 1 << ": warning: " << message << '\n';
  }
  std::string text() const { return errors_.str(); }

 private:
  std::string path_;
  std::ostringstream errors_;
};

void collect_locations(const pb::Message& msg, const pb::TextFormat::ParseInfoTree* tree, const std::string& prefix,
                       std::map<std::string, Location>& out) {
  if (tree == nullptr) return;
  const pb::Reflection* refl = msg.GetReflection();
  std::vector<const pb::FieldDescriptor*> fields;
  refl->ListFields(msg, &fields);
  for (const auto* f : fields) {
    const std::string base = prefix.empty() ? f->name() : prefix + "." + f->name();
    const int n = f->is_repeated() ? refl->FieldSize(msg, f) : 1;
    for (int i = 0; i < n; ++i) {
      const int index = f->is_repeated() ? i : -1;
      const std::string key = f->is_repeated() ? base + "[" + std::to_string(i) + "]" : base;
      const auto loc = tree->GetLocation(f, index);
      if (loc.line >= 0) out[key] = Location{loc.line + 1, loc.column + 1};
      if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
        const pb::Message& sub = f->is_repeated() ? refl->GetRepeatedMessage(msg, f, i) : refl->GetMessage(msg, f);
        collect_locations(sub, tree->GetTreeForNested(f, index), key, out);
      }
    }
  }
}

std::string resolve(const std::string& dir, const std::string& p) {
  if (p.empty()) return p;
  fs::path path(p);
  if (path.is_absolute()) return path.string();
  return (fs::path(dir) / path).lexically_normal().string();
}

}  // namespace

std::string Mission::camera_path() const { return resolve(dir, config.camera()); }

std::vector<std::string> Mission::plugin_dirs() const {
  std::vector<std::string> out;
  for (const auto& d : config.plugin_dirs()) out.push_back(resolve(dir, d));
  return out;
}

std::string Mission::where(const std::string& field_path) const {
  std::string key = field_path;
  while (!key.empty()) {
    auto it = locations.find(key);
    if (it != locations.end())
      return path + ":" + std::to_string(it->second.line) + ":" + std::to_string(it->second.column) + ": ";
    const size_t cut = key.find_last_of(".[");
    if (cut == std::string::npos) break;
    key = key.substr(0, cut);
  }
  return path + ": ";
}

std::string resolve_mission_path(const std::string& path_or_name) {
  boost::system::error_code ec;
  if (fs::exists(path_or_name, ec)) return path_or_name;
  const bool bare_name = path_or_name.find('/') == std::string::npos;
  if (bare_name) {
    const std::string file = path_or_name + (fs::path(path_or_name).extension().empty() ? ".pbtxt" : "");
    std::vector<fs::path> roots;
    const fs::path exe_dir = boost::dll::program_location(ec).parent_path();
    if (!ec) {
      roots.push_back(exe_dir / ".." / "share" / "aie" / "config");
    }
    if (std::string(AIE_SOURCE_CONFIG_DIR).size()) roots.emplace_back(AIE_SOURCE_CONFIG_DIR);
    if (std::string(AIE_INSTALL_CONFIG_DIR).size()) roots.emplace_back(AIE_INSTALL_CONFIG_DIR);
    roots.emplace_back("config");
    for (const auto& r : roots) {
      const fs::path cand = r / "missions" / file;
      if (fs::exists(cand, ec)) return cand.lexically_normal().string();
    }
  }
  throw MissionError(path_or_name + ": mission file not found" +
                     (bare_name ? " (nor a mission of that name in config/missions)" : ""));
}

Mission parse_mission(const std::string& text, const std::string& path) {
  Mission m;
  m.path = path;
  m.dir = fs::path(path).parent_path().string();
  if (m.dir.empty()) m.dir = ".";
  Collector errors(path);
  pb::TextFormat::Parser parser;
  pb::TextFormat::ParseInfoTree tree;
  parser.RecordErrorsTo(&errors);
  parser.WriteLocationsTo(&tree);
  if (!parser.ParseFromString(text, &m.config)) {
    std::string e = errors.text();
    if (!e.empty() && e.back() == '\n') e.pop_back();
    throw MissionError(e.empty() ? path + ": cannot parse mission" : e);
  }
  collect_locations(m.config, &tree, "", m.locations);
  // A relative vocabulary is the mission file's, as camera and plugin_dirs are,
  // so a mission folder can be moved whole.
  if (m.config.has_slam() && m.config.slam().has_vocabulary())
    m.config.mutable_slam()->set_vocabulary(resolve(m.dir, m.config.slam().vocabulary()));
  return m;
}

Mission load_mission(const std::string& path_or_name) {
  const std::string path = resolve_mission_path(path_or_name);
  std::ifstream f(path);
  if (!f) throw MissionError(path + ": cannot read mission file");
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_mission(ss.str(), path);
}

void validate_params(const Mission& m, const PluginLibrary& lib, const aie::v1::ParamSet& params,
                     const std::string& field) {
  std::vector<aie::v1::ParamSpec> specs(lib.descriptor().params().begin(), lib.descriptor().params().end());
  try {
    aie::sdk::Params checked(specs, params, lib.name());
  } catch (const aie::sdk::ParamError& e) {
    // Point at the last entry naming that parameter (the one that counts).
    std::string at = field;
    for (int i = 0; i < params.params_size(); ++i)
      if (params.params(i).name() == e.param) at = field + "[" + std::to_string(i) + "]";
    throw MissionError(m.where(at) + e.what());
  }
}

namespace {

// The ParamSet a plan step runs with, keyed by position, for error messages.
void validate_plan(const Mission& m, const PluginRegistry& reg, const aie::v1::EnhancementPlan& plan,
                   const std::string& prefix) {
  std::map<std::string, const aie::v1::PluginRef*> enhancers;
  for (const auto& e : m.config.enhancers()) enhancers[e.plugin()] = &e;
  auto check_step = [&](const aie::v1::Step& step, const std::string& path) {
    if (!enhancers.count(step.plugin()))
      throw MissionError(m.where(path + ".plugin") + path + ".plugin: '" + step.plugin() +
                         "' is not one of the mission's enhancers");
    auto lib = reg.get(step.plugin(), AIE_KIND_ENHANCER, "enhancer of " + path);
    // The step's overrides are checked on their own, then over the mission's values.
    validate_params(m, *lib, aie::sdk::to_param_set(step.params()), path + ".params");
  };
  for (int s = 0; s < plan.stages_size(); ++s) {
    const auto& st = plan.stages(s);
    const std::string sp = prefix + ".stages[" + std::to_string(s) + "]";
    if (st.has_step()) {
      check_step(st.step(), sp + ".step");
    } else if (st.has_parallel()) {
      if (st.parallel().branches_size() < 2)
        throw MissionError(m.where(sp) + sp + ".parallel: a parallel group needs at least two branches");
      for (int b = 0; b < st.parallel().branches_size(); ++b) {
        const auto& br = st.parallel().branches(b);
        const std::string bp = sp + ".parallel.branches[" + std::to_string(b) + "]";
        if (br.weight() < 0) throw MissionError(m.where(bp) + bp + ".weight must not be negative");
        for (int k = 0; k < br.steps_size(); ++k) check_step(br.steps(k), bp + ".steps[" + std::to_string(k) + "]");
      }
    } else {
      throw MissionError(m.where(sp) + sp + ": a stage needs a step or a parallel group");
    }
  }
}

// A fusion plugin's text parameters named *_enhancer (fusion's lowlight_enhancer
// and turbid_enhancer) name the enhancers its plans may run: each must be one
// of the mission's, or every frame given that plan fails at run time.
void check_fusion_enhancers(const Mission& m, const PluginLibrary& fusion) {
  const auto& c = m.config;
  std::vector<aie::v1::ParamSpec> specs(fusion.descriptor().params().begin(), fusion.descriptor().params().end());
  const aie::sdk::Params values(specs, aie::sdk::to_param_set(c.fusion().params()), fusion.name());
  std::string listed;
  for (const auto& e : c.enhancers()) listed += (listed.empty() ? "" : ", ") + e.plugin();
  for (const auto& spec : specs) {
    const std::string& name = spec.name();
    const std::string suffix = "_enhancer";
    if (spec.type() != aie::v1::PARAM_TEXT || name.size() <= suffix.size() ||
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
      continue;
    const std::string& planned = values.text(name);
    if (planned.empty()) continue;
    bool found = false;
    for (const auto& e : c.enhancers()) found = found || e.plugin() == planned;
    if (found) continue;
    std::string field = "fusion";
    bool from_mission = false;
    for (int i = 0; i < c.fusion().params_size(); ++i)
      if (c.fusion().params(i).name() == name) field = "fusion.params[" + std::to_string(i) + "]", from_mission = true;
    throw MissionError(m.where(field) + "fusion: '" + fusion.name() + "' can plan '" + planned + "' (its parameter " +
                       name + (from_mission ? "" : ", by default") + "), which is not one of the mission's enhancers (" +
                       (listed.empty() ? std::string("none") : listed) + "): add enhancers { plugin: \"" + planned +
                       "\" } or set " + name + " to one of them");
  }
}

}  // namespace

void validate_mission(const Mission& m, const PluginRegistry& reg) {
  const auto& c = m.config;
  auto plugin_error = [&](const std::string& field, const std::exception& e) {
    throw MissionError(m.where(field) + field + ": " + e.what());
  };
  if (c.has_classifier() != c.has_fusion())
    throw MissionError(m.where(c.has_classifier() ? "classifier" : "fusion") +
                       "an adaptive mission needs both a classifier and a fusion plugin");
  if (m.adaptive() && c.fixed_plan().stages_size() > 0)
    throw MissionError(m.where("fixed_plan") + "fixed_plan: a mission is either adaptive (classifier + fusion) or "
                       "runs a fixed plan, not both");
  if (!c.camera().empty()) {
    boost::system::error_code ec;
    if (!fs::exists(m.camera_path(), ec))
      throw MissionError(m.where("camera") + "camera: file not found: " + m.camera_path());
  }
  for (int i = 0; i < c.plugin_dirs_size(); ++i) {
    boost::system::error_code ec;
    const std::string d = resolve(m.dir, c.plugin_dirs(i));
    if (!fs::is_directory(d, ec))
      throw MissionError(m.where("plugin_dirs[" + std::to_string(i) + "]") + "plugin_dirs: not a directory: " + d);
  }
  if (c.has_classifier()) {
    try {
      auto lib = reg.get(c.classifier().plugin(), AIE_KIND_CLASSIFIER, "classifier");
      validate_params(m, *lib, aie::sdk::to_param_set(c.classifier().params()), "classifier.params");
    } catch (const PluginError& e) {
      plugin_error("classifier.plugin", e);
    }
  }
  if (c.has_fusion()) {
    try {
      auto lib = reg.get(c.fusion().plugin(), AIE_KIND_FUSION, "fusion");
      validate_params(m, *lib, aie::sdk::to_param_set(c.fusion().params()), "fusion.params");
      check_fusion_enhancers(m, *lib);
    } catch (const PluginError& e) {
      plugin_error("fusion.plugin", e);
    }
  }
  std::map<std::string, int> seen;
  for (int i = 0; i < c.enhancers_size(); ++i) {
    const std::string f = "enhancers[" + std::to_string(i) + "]";
    if (seen.count(c.enhancers(i).plugin()))
      throw MissionError(m.where(f) + f + ": enhancer '" + c.enhancers(i).plugin() + "' is listed twice");
    seen[c.enhancers(i).plugin()] = i;
    try {
      auto lib = reg.get(c.enhancers(i).plugin(), AIE_KIND_ENHANCER, f);
      validate_params(m, *lib, aie::sdk::to_param_set(c.enhancers(i).params()), f + ".params");
    } catch (const PluginError& e) {
      plugin_error(f + ".plugin", e);
    }
  }
  try {
    validate_plan(m, reg, c.fixed_plan(), "fixed_plan");
  } catch (const PluginError& e) {
    plugin_error("fixed_plan", e);
  }
  if (const auto problem = aie::slam_settings::check(c.slam()))
    throw MissionError(m.where(problem->field) + problem->message);
}

}  // namespace aie::host
