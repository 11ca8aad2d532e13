#include "src/plan.hpp"

#include <charconv>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <toml++/toml.h>

namespace jamdem {

namespace fs = std::filesystem;

namespace {

struct PlanKey {
  const char* path;
  const char* type;
  const char* help;
};

const PlanKey kPlanKeys[] = {
    {"plan.profile", "a string", "base profile file, relative to the plan; the plan's own sections override it"},
    {"plan.threads", "an integer", "OpenMP threads of each run (default 1; --threads overrides it)"},
    {"axes.<section>.<key>", "a list", "one axis: a profile key and its values; the plan runs every combination"},
};

// The value of a TOML node as TOML text (what a --set would say).
std::string toml_text(const toml::node& n) {
  std::ostringstream out;
  n.visit([&](const auto& v) { out << v; });
  return out.str();
}

// A value as it appears in a run's directory name: readable, and distinct
// for distinct values (numbers in their shortest exact form).
std::string name_text(const toml::node& n) {
  std::string s;
  if (const auto v = n.value_exact<std::string>()) {
    s = *v;
  } else if (n.is_floating_point()) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, *n.value<double>());
    s.assign(buf, r.ptr);
  } else {
    s = toml_text(n);
  }
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '+' && c != '-') c = '_';
  return s;
}

// Every leaf of a table as (dotted path, node).
void flatten(const toml::table& t, const std::string& prefix, std::vector<std::pair<std::string, const toml::node*>>& out) {
  for (const auto& [key, node] : t) {
    const std::string path = prefix.empty() ? std::string(key.str()) : prefix + "." + std::string(key.str());
    if (const toml::table* sub = node.as_table())
      flatten(*sub, path, out);
    else
      out.emplace_back(path, &node);
  }
}

void set_path(toml::table& t, const std::string& path, const toml::node& value) {
  const std::string section = path.substr(0, path.find('.')), key = path.substr(path.find('.') + 1);
  if (!t.contains(section)) t.insert(section, toml::table{});
  t[section].as_table()->insert_or_assign(key, value);
}

struct Axis {
  std::string key;
  std::string label;  // in run names: the key's last part, or all of it where two axes share that
  std::vector<const toml::node*> values;
};

}  // namespace

Plan parse_plan(const std::string& text, const std::string& source, const fs::path& directory) {
  auto fail = [&](const std::string& what) { throw ProfileError(source + ": " + what); };
  toml::table t;
  try {
    t = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream msg;
    msg << source << ":" << e.source().begin.line << ":" << e.source().begin.column
        << ": not valid TOML: " << e.description();
    throw ProfileError(msg.str());
  }
  Plan plan;
  plan.source = source;
  plan.text = text;

  toml::table base;
  if (const toml::table* p = t["plan"].as_table()) {
    for (const auto& [key, node] : *p) {
      const std::string k(key.str());
      if (k == "profile") {
        const auto file = node.value_exact<std::string>();
        if (!file) fail("'plan.profile' must be a string: the base profile's path, relative to the plan");
        const fs::path path = fs::path(*file).is_absolute() ? fs::path(*file) : directory / *file;
        (void)load_profile(path.string());  // its own errors, named by its own file
        // Its text as written, not resolved: derived keys (prepare_rate)
        // must follow what the plan and the axes change.
        std::ifstream in(path);
        std::ostringstream raw;
        raw << in.rdbuf();
        base = toml::parse(raw.str(), path.string());
      } else if (k == "threads") {
        const auto n = node.value_exact<std::int64_t>();
        if (!n || *n < 1 || *n > 4096) fail("'plan.threads' must be an integer between 1 and 4096");
        plan.threads = static_cast<int>(*n);
      } else {
        fail("unknown key 'plan." + k + "'; the keys of [plan] are: plan.profile, plan.threads");
      }
    }
  } else if (t.contains("plan")) {
    fail("'plan' must be a section [plan]");
  }

  // The plan's own profile sections apply to every run.
  std::set<std::string> fixed;
  for (const auto& [key, node] : t) {
    const std::string section(key.str());
    if (section == "plan" || section == "axes") continue;
    const toml::table* sec = node.as_table();
    if (!sec) fail("'" + section + "' must be a section [" + section + "] of profile keys, or [plan] or [axes]");
    std::vector<std::pair<std::string, const toml::node*>> leaves;
    flatten(*sec, section, leaves);
    for (const auto& [path, value] : leaves) {
      if (!is_profile_key(path)) fail(unknown_key_message(path));
      set_path(base, path, *value);
      fixed.insert(path);
    }
  }

  std::vector<Axis> axes;
  const toml::table* axes_table = t["axes"].as_table();
  if (!axes_table && t.contains("axes")) fail("'axes' must be a section [axes] of lists, e.g. scene.seed = [1, 2]");
  if (axes_table) {
    std::vector<std::pair<std::string, const toml::node*>> leaves;
    flatten(*axes_table, "", leaves);
    std::set<std::string> seen;
    for (const auto& [path, node] : leaves) {
      if (!is_profile_key(path)) fail("axis '" + path + "': " + unknown_key_message(path));
      if (!seen.insert(path).second)
        fail("axis '" + path + "' is given twice in [axes] (once quoted, once dotted?): keep one");
      if (fixed.count(path))
        fail("'" + path + "' is both an axis and fixed in [" + path.substr(0, path.find('.')) +
             "]: remove one of the two");
      const toml::array* values = node->as_array();
      if (!values) fail("axis '" + path + "' must be a list of values, e.g. " + path + " = [1, 2]");
      if (values->empty()) fail("axis '" + path + "' is empty: give it at least one value, or remove it");
      Axis a{path, path.substr(path.find('.') + 1), {}};
      for (const toml::node& v : *values) a.values.push_back(&v);
      axes.push_back(a);
    }
  }
  for (Axis& a : axes)
    for (const Axis& b : axes)
      if (&a != &b && a.key.substr(a.key.find('.') + 1) == b.key.substr(b.key.find('.') + 1)) a.label = a.key;
  for (const Axis& a : axes) plan.axis_keys.push_back(a.key);

  // The cross product, last axis fastest.
  std::size_t count = 1;
  for (const Axis& a : axes) count *= a.values.size();
  if (count > 100000) fail("the axes make " + std::to_string(count) + " runs; a plan holds at most 100000");
  std::map<std::string, std::string> names;  // name -> the axis values that made it first
  for (std::size_t r = 0; r < count; ++r) {
    PlannedRun run;
    toml::table profile = base;
    std::size_t rest = r;
    std::vector<const toml::node*> chosen(axes.size());
    for (std::size_t k = axes.size(); k-- > 0;) {
      chosen[k] = axes[k].values[rest % axes[k].values.size()];
      rest /= axes[k].values.size();
    }
    std::string described;
    for (std::size_t k = 0; k < axes.size(); ++k) {
      set_path(profile, axes[k].key, *chosen[k]);
      run.axes.emplace_back(axes[k].key, toml_text(*chosen[k]));
      run.name += (k ? "_" : "") + axes[k].label + "-" + name_text(*chosen[k]);
      described += (k ? ", " : "") + axes[k].key + " = " + toml_text(*chosen[k]);
    }
    if (axes.empty()) run.name = "run";
    if (const auto [it, added] = names.emplace(run.name, described); !added)
      fail("runs (" + it->second + ") and (" + described + ") would share the directory name '" + run.name +
           "': make the axis values distinct");
    std::ostringstream resolved;
    resolved << toml::toml_formatter(profile) << "\n";
    run.profile = parse_profile(resolved.str(), source + ", run '" + run.name + "' (" + described + ")");
    plan.runs.push_back(std::move(run));
  }
  return plan;
}

Plan load_plan(const fs::path& file) {
  std::ifstream in(file);
  if (!in)
    throw ProfileError("cannot read plan '" + file.string() +
                       "': check the path (shipped plans are in plans/, e.g. plans/demo.toml)");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_plan(text.str(), file.string(), file.parent_path());
}

std::string plan_reference() {
  std::string out = "| key | type | meaning |\n|---|---|---|\n";
  for (const PlanKey& k : kPlanKeys) out += std::string("| `") + k.path + "` | " + k.type + " | " + k.help + " |\n";
  out += "| `<section>.<key>` | as in a profile | fixed for every run (any key of `jamdem keys`) |\n";
  return out;
}

}  // namespace jamdem
