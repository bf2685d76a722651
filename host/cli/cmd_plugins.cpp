// aie plugins: every plugin found, with its parameters; refused files and why.
#include <iomanip>
#include <iostream>

#include "aie/host/json.hpp"
#include "aie/sdk/params.hpp"
#include "command.hpp"
#include "common.hpp"

namespace {

using aie::host::JsonObject;
using aie::host::json_escape;

std::string range_text(const aie::v1::ParamSpec& s) {
  std::ostringstream o;
  if (s.has_min() || s.has_max()) {
    o << '[';
    if (s.has_min()) o << s.min(); else o << "-inf";
    o << ", ";
    if (s.has_max()) o << s.max(); else o << "inf";
    o << ']';
  } else if (s.choices_size()) {
    for (int i = 0; i < s.choices_size(); ++i) o << (i ? "|" : "") << s.choices(i);
  }
  return o.str();
}

std::string spec_json(const aie::v1::ParamSpec& s) {
  JsonObject o;
  o.add("name", s.name()).add("type", aie::sdk::type_name(s.type()));
  aie::v1::ParamSet one;
  auto* p = one.add_params();
  p->set_name("default");
  const auto& d = s.default_value();
  switch (d.value_case()) {
    case aie::v1::ParamValue::kNumber: o.add("default", d.number()); break;
    case aie::v1::ParamValue::kInteger: o.add("default", static_cast<long long>(d.integer())); break;
    case aie::v1::ParamValue::kFlag: o.add("default", d.flag()); break;
    case aie::v1::ParamValue::kText: o.add("default", d.text()); break;
    default: o.raw("default", "null");
  }
  if (s.has_min()) o.add("min", s.min());
  if (s.has_max()) o.add("max", s.max());
  if (s.choices_size()) {
    std::vector<std::string> c;
    for (const auto& x : s.choices()) c.push_back(json_escape(x));
    o.add("choices", c);
  }
  o.add("unit", s.unit()).add("description", s.description());
  return o.str();
}

int run_plugins(int argc, char** argv) {
  namespace po = aie::cli::po;
  po::options_description desc("aie plugins");
  desc.add_options()("help,h", "show this help")("json", "one JSON document for machines")(
      "mission", po::value<std::string>(), "also search this mission's plugin_dirs");
  aie::cli::add_plugin_options(desc);
  po::variables_map vm;
  int rc = 0;
  if (!aie::cli::parse_command_line(argc, argv, desc, nullptr, vm, "aie plugins [--json] [--plugin-path DIR]...", &rc))
    return rc;
  std::unique_ptr<aie::host::Mission> mission;
  if (vm.count("mission")) mission = std::make_unique<aie::host::Mission>(aie::host::load_mission(vm["mission"].as<std::string>()));
  const auto reg = aie::cli::make_registry(vm, mission.get());

  if (vm.count("json")) {
    std::vector<std::string> plugins, rejected, dirs;
    for (const auto& lib : reg.entries()) {
      const auto& d = lib.descriptor;
      std::vector<std::string> params;
      for (const auto& s : d.params()) params.push_back(spec_json(s));
      JsonObject o;
      o.add("name", d.name())
          .add("kind", aie::host::kind_name(d.kind()))
          .add("version", d.version())
          .add("abi", static_cast<unsigned>(d.abi_version()))
          .add("file", lib.path)
          .add("description", d.description())
          .add("parameters", params);
      plugins.push_back(o.str());
    }
    for (const auto& r : reg.rejections()) rejected.push_back(JsonObject().add("file", r.path).add("reason", r.reason).str());
    for (const auto& d : reg.searched_dirs()) dirs.push_back(json_escape(d));
    std::cout << JsonObject().add("abi", static_cast<unsigned>(AIE_ABI_VERSION)).add("plugins", plugins).add("rejected", rejected).add("searched", dirs).str()
              << '\n';
    return 0;
  }

  std::cout << "host ABI " << AIE_ABI_VERSION << "; searched:";
  for (const auto& d : reg.searched_dirs()) std::cout << "\n  " << d;
  std::cout << "\n\n";
  // The descriptors as the scanner read them: listing loads no plugin in this process.
  if (reg.entries().empty()) std::cout << "no plugins found\n";
  for (const auto& lib : reg.entries()) {
    const auto& d = lib.descriptor;
    std::cout << d.name() << "  (" << aie::host::kind_name(d.kind()) << ", version " << d.version() << ", ABI "
              << d.abi_version() << ")\n  " << d.description() << "\n  file: " << lib.path << '\n';
    if (d.params_size()) std::cout << "  parameters:\n";
    for (const auto& s : d.params()) {
      std::cout << "    " << std::left << std::setw(18) << s.name() << std::setw(8) << aie::sdk::type_name(s.type())
                << " default " << std::setw(10) << aie::sdk::value_to_string(s.default_value()) << ' '
                << std::setw(16) << range_text(s) << ' ' << s.description();
      if (!s.unit().empty()) std::cout << " [" << s.unit() << ']';
      std::cout << '\n';
    }
    std::cout << '\n';
  }
  for (const auto& r : reg.rejections()) std::cout << "refused: " << r.path << ": " << r.reason << '\n';
  return 0;
}

}  // namespace

AIE_COMMAND(plugins, "list the plugins found, their kinds, versions and parameters", run_plugins)
