#include "sim/scene.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <sstream>
#include <toml++/toml.h>

#include "core/error.hpp"
#include "core/line_reader.hpp"
#include "core/units.hpp"
#include "sim/contact/registry.hpp"
#include "sim/lateral_boundaries.hpp"

namespace tx::sim {

namespace {

enum class Kind { quantity, integer, string, boolean };

struct Key {
  std::string_view name;
  Kind kind;
  Dim dim;
  double lo, hi;  ///< allowed range
  bool lo_open, hi_open;
  std::optional<std::string_view> def;  ///< default as text (nullopt = required)
  std::string_view doc;
  std::string_view choices = {};  ///< for strings: "a|b|c"
};

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::optional<std::string_view> kRequired = std::nullopt;

const std::string& contact_law_choices() {
  static const std::string c = contact::law_choices();
  return c;
}

const char* const kMaterialTables[] = {"materials.grain_grain", "materials.grain_platen", "materials.grain_membrane"};

// Keys of the sample and its grains.
std::vector<Key> sample_and_grain_keys() {
  return {
      {"name", Kind::string, Dim::dimensionless, 0, 0, false, false, "triax", "run name (figure titles)"},
      {"seed", Kind::integer, Dim::dimensionless, 0, 9.0e15, false, false, "1", "random seed of sample generation"},
      {"sample.height", Kind::quantity, Dim::length, 0, kInf, true, false, kRequired, "sample height h (paper: 76 mm)"},
      {"sample.diameter", Kind::quantity, Dim::length, 0, kInf, true, false, kRequired,
       "sample diameter d (paper: 38 mm)"},
      {"grains.count", Kind::integer, Dim::dimensionless, 0, 1e8, false, false, "0",
       "number of grains; 0 = derived from void_ratio, d50 and the sample volume. If given, the PSD is scaled so that "
       "count grains reach void_ratio"},
      {"grains.void_ratio", Kind::quantity, Dim::dimensionless, 0.3, 5, false, false, kRequired,
       "target void ratio e0 of the growth (denser than the grains can pack in the sample: the growth stops at the "
       "jam, with a warning naming the e kept)"},
      {"grains.d50", Kind::quantity, Dim::length, 0, kInf, true, false, kRequired,
       "median grain diameter (mass-based; paper 1.7 mm)"},
      {"grains.cu", Kind::quantity, Dim::dimensionless, 1, 5.9, false, false, "1.34",
       "uniformity coefficient d60/d10 (linear mass-passing PSD)"},
      {"grains.density", Kind::quantity, Dim::density, 0, kInf, true, false, kRequired, "grain density (used for I)"},
      {"grains.mass_scaling", Kind::quantity, Dim::dimensionless, 1, 1e12, false, false, "1",
       "factor on grain masses and inertias (density scaling: dt x sqrt(f); I is reported with the scaled density)"},
      {"grains.placement_scale", Kind::quantity, Dim::dimensionless, 0.2, 1, false, true, "0.7",
       "radius factor at random placement, before growth"},
      {"grains.growth_steps", Kind::integer, Dim::dimensionless, 1, 1e9, false, false, "20000",
       "steps of radius growth to the target void ratio at the full rate (while the grains are apart; the growth slows "
       "as the packing carries stress)"},
      {"grains.compaction_stress", Kind::quantity, Dim::pressure, 0, kInf, true, false, "6MPa",
       "growth servo: the growth slows as the packing carries stress and holds this mean stress (at least the "
       "confining pressure) until the packing jams or reaches void_ratio; frictionless, then unloaded to "
       "handover_stress_ratio x p. Higher is denser (the jammed packing rearranges under it) and faster; the overlaps "
       "grow as stress^(2/3)"},
      {"grains.handover_stress_ratio", Kind::quantity, Dim::dimensionless, 0, 1, true, false, "0.1",
       "a jammed packing is unloaded (frictionless) to this mean stress, x the confining pressure, before the "
       "consolidation"},
  };
}

// Keys of the contact law and the [materials.*] tables.
std::vector<Key> material_keys() {
  return {
      {"contact.law", Kind::string, Dim::dimensionless, 0, 0, false, false, "hertz_mindlin",
       "contact law of every contact (grain-grain, platens, lateral boundary), its parameters from the [materials.*] "
       "tables",
       contact_law_choices()},
      {"materials.grain_grain.youngs_modulus", Kind::quantity, Dim::pressure, 0, kInf, true, false, kRequired,
       "grain Young's modulus E (paper 70 GPa)"},
      {"materials.grain_grain.poisson_ratio", Kind::quantity, Dim::dimensionless, -0.99, 0.5, false, true, "0.2",
       "grain Poisson ratio"},
      {"materials.grain_grain.friction", Kind::quantity, Dim::dimensionless, 0, 10, false, false, kRequired,
       "grain-grain friction coefficient (paper 0.2)"},
      {"materials.grain_grain.restitution", Kind::quantity, Dim::dimensionless, 0, 1, true, false, "0.5",
       "grain-grain restitution (1 = no viscous damping)"},
      {"materials.grain_platen.youngs_modulus", Kind::quantity, Dim::pressure, 0, kInf, true, false, "210GPa",
       "platen Young's modulus"},
      {"materials.grain_platen.poisson_ratio", Kind::quantity, Dim::dimensionless, -0.99, 0.5, false, true, "0.3",
       "platen Poisson ratio"},
      {"materials.grain_platen.friction", Kind::quantity, Dim::dimensionless, 0, 10, false, false, "0",
       "grain-platen friction (paper: frictionless)"},
      {"materials.grain_platen.restitution", Kind::quantity, Dim::dimensionless, 0, 1, true, false, "0.5",
       "grain-platen restitution"},
      {"materials.grain_membrane.youngs_modulus", Kind::quantity, Dim::pressure, 0, kInf, true, false, "1.4MPa",
       "lateral boundary contact modulus (membrane E_m)"},
      {"materials.grain_membrane.poisson_ratio", Kind::quantity, Dim::dimensionless, -0.99, 0.5, false, true, "0.3",
       "lateral boundary Poisson ratio"},
      {"materials.grain_membrane.friction", Kind::quantity, Dim::dimensionless, 0, 0, false, false, "0",
       "grain-membrane friction (frictionless: must be 0)"},
      {"materials.grain_membrane.restitution", Kind::quantity, Dim::dimensionless, 0, 1, true, false, "1",
       "grain-membrane restitution (-> damping_ratio of the boundary contact)"},
  };
}

// Keys of damping, the lateral boundary and the membrane.
std::vector<Key> boundary_keys() {
  return {
      {"damping.local", Kind::quantity, Dim::dimensionless, 0, 1, false, true, "0",
       "local non-viscous (Cundall) damping alpha on grains, 0 = off"},
      {"lateral.model", Kind::string, Dim::dimensionless, 0, 0, false, false, "faceted",
       "lateral boundary (sim/lateral_boundaries.cpp)", lateral_boundary_choices()},
      {"lateral.servo_gain", Kind::quantity, Dim::dimensionless, 0, 1, true, false, "0.5",
       "rigid cylinder: servo gain alpha"},
      {"lateral.max_velocity", Kind::quantity, Dim::velocity, 0, kInf, true, false, "0.05m/s",
       "rigid cylinder: largest radial wall speed"},
      {"membrane.youngs_modulus", Kind::quantity, Dim::pressure, 0, kInf, true, false, "1.4MPa", "membrane E_m"},
      {"membrane.poisson_ratio", Kind::quantity, Dim::dimensionless, -0.99, 0.5, false, true, "0.3", "membrane nu_m"},
      {"membrane.thickness", Kind::quantity, Dim::length, 0, kInf, true, false, "0.3mm", "membrane thickness t_m"},
      {"membrane.density", Kind::quantity, Dim::density, 0, kInf, true, false, "1100kg/m3", "membrane density"},
      {"membrane.mass_scaling", Kind::quantity, Dim::dimensionless, 0, 1e12, true, false, "1",
       "factor on membrane nodal masses"},
      {"membrane.layers", Kind::integer, Dim::dimensionless, 0, 1e5, false, false, "12",
       "faceted: facet layers (the bonded lattice uses membrane.rings)"},
      {"membrane.rings", Kind::integer, Dim::dimensionless, 0, 1e5, false, false, "0",
       "bonded: sphere rings including the two attached ones (0 = as many as fit along the height without gaps)"},
      {"membrane.nodes_per_layer", Kind::integer, Dim::dimensionless, 0, 1e6, false, false, "0",
       "nodes/spheres per ring (0 = derived)"},
      {"membrane.sphere_radius", Kind::quantity, Dim::length, 0, kInf, true, false, "0.8mm",
       "bonded: lattice sphere radius"},
      {"membrane.arrangement", Kind::string, Dim::dimensionless, 0, 0, false, false, "hexagonal", "bonded: lattice",
       "hexagonal|square"},
      {"membrane.local_damping", Kind::quantity, Dim::dimensionless, 0, 1, false, true, "0.1",
       "Cundall damping on membrane nodes"},
      {"membrane.stop_on_escape", Kind::boolean, Dim::dimensionless, 0, 0, false, false, "false",
       "bonded: stop when a grain escapes"},
  };
}

// Keys of loading, output and numerics.
std::vector<Key> loading_and_numerics_keys() {
  return {
      {"loading.confining_pressure", Kind::quantity, Dim::pressure, 0, kInf, true, false, kRequired,
       "confining pressure p (paper 60 / 300 kPa)"},
      {"loading.ramp_time", Kind::quantity, Dim::time, 0, kInf, true, false, "2ms",
       "consolidation: time to ramp the pressure from 0 to p"},
      {"loading.equilibrium_tolerance", Kind::quantity, Dim::dimensionless, 0, 1, true, false, "0.01",
       "unbalanced-force ratio ending relaxation and consolidation"},
      {"loading.resultant_tolerance", Kind::quantity, Dim::dimensionless, 0, 1, true, false, "0.005",
       "first moment of the unbalanced forces of grains and of membrane nodes (the Eq. 4-6 static residual), relative "
       "to p, ending consolidation"},
      {"loading.pressure_tolerance", Kind::quantity, Dim::dimensionless, 0, 1, true, false, "0.01",
       "relative error on p and the top platen stress ending consolidation"},
      {"loading.max_consolidation_steps", Kind::integer, Dim::dimensionless, 1, 1e12, false, false, "2000000",
       "consolidation gives up (error) after this many steps"},
      {"loading.shear_velocity", Kind::quantity, Dim::velocity, 0, kInf, true, false, kRequired,
       "bottom platen speed during shear (paper 0.1 m/s)"},
      {"loading.target_axial_strain", Kind::quantity, Dim::dimensionless, 0, 0.9, true, false, kRequired,
       "shear ends at this eps_a = 1 - H/H0"},
      {"loading.platen_servo_gain", Kind::quantity, Dim::dimensionless, 0, 1, true, false, "0.05",
       "top platen servo gain during consolidation"},
      {"loading.platen_max_velocity", Kind::quantity, Dim::velocity, 0, kInf, true, false, "0.05m/s",
       "top platen largest servo speed"},
      {"output.every_steps", Kind::integer, Dim::dimensionless, 1, 1e12, false, false, "20000",
       "frame every N steps (generation, consolidation; shear if every_strain = 0)"},
      {"output.every_strain", Kind::quantity, Dim::dimensionless, 0, 1, false, false, "0.005",
       "shear frame every this axial-strain increment (0 = use every_steps)"},
      {"numerics.timestep_safety", Kind::quantity, Dim::dimensionless, 0, 1, true, false, "0.25",
       "dt = safety x critical timestep"},
      {"numerics.timestep", Kind::quantity, Dim::time, 0, kInf, false, false, "0",
       "explicit dt (0 = automatic); above the critical timestep is refused"},
      {"numerics.skin", Kind::quantity, Dim::length, 0, kInf, false, false, "0", "Verlet skin (0 = 0.15 d50)"},
      {"numerics.threads", Kind::integer, Dim::dimensionless, 0, 1024, false, false, "0",
       "OpenMP threads (0 = default)"},
      {"numerics.check_every", Kind::integer, Dim::dimensionless, 1, 1e9, false, false, "100",
       "steps between equilibrium / escape checks"},
  };
}

// The scene's own keys. Ranges are inclusive unless *_open; defaults are parsed like file
// values. The schema adds the contact laws' keys to every [materials.*] table (schema()).
const std::vector<Key>& base_schema() {
  static const std::vector<Key> k = [] {
    std::vector<Key> all;
    for (auto part : {sample_and_grain_keys, material_keys, boundary_keys, loading_and_numerics_keys}) {
      std::vector<Key> keys = part();
      all.insert(all.end(), std::make_move_iterator(keys.begin()), std::make_move_iterator(keys.end()));
    }
    return all;
  }();
  return k;
}

// The base keys, with every law's own keys after each [materials.*] table's.
const std::vector<Key>& schema() {
  static const std::vector<Key> k = [] {
    static std::vector<std::string> names;  // storage of the composed names (reserved: never reallocates)
    names.reserve(64);
    std::vector<Key> out;
    for (const Key& b : base_schema()) {
      out.push_back(b);
      for (const char* table : kMaterialTables) {
        if (b.name != std::string(table) + ".restitution") continue;
        contact::for_each_law([&](auto t) {
          for (const LawKey& lk : decltype(t)::type::keys) {
            names.push_back(std::string(table) + "." + std::string(lk.leaf));
            out.push_back({names.back(), Kind::quantity, lk.dim, lk.lo, lk.hi, lk.lo_open, lk.hi_open, lk.def, lk.doc});
          }
        });
      }
    }
    return out;
  }();
  return k;
}

const Key* find_key(std::string_view name) {
  for (const Key& k : schema())
    if (k.name == name) return &k;
  return nullptr;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string did_you_mean(std::string_view name) {
  std::string_view best;
  std::size_t bd = 1000;
  const std::string_view leaf = name.substr(name.rfind('.') == std::string_view::npos ? 0 : name.rfind('.') + 1);
  std::vector<std::string_view> names;
  for (const Key& k : schema()) {
    names.push_back(k.name);
    for (std::size_t p = k.name.find('.'); p != std::string_view::npos; p = k.name.find('.', p + 1))
      names.push_back(k.name.substr(0, p));
  }
  for (std::string_view kn : names) {
    const Key kk{kn, Kind::string, Dim::dimensionless, 0, 0, false, false, "", ""};
    const Key& k = kk;
    std::size_t d = edit_distance(name, k.name);
    const std::string_view kl = k.name.substr(k.name.rfind('.') == std::string_view::npos ? 0 : k.name.rfind('.') + 1);
    if (kl == leaf) d = std::min<std::size_t>(d, 2);
    if (d < bd) {
      bd = d;
      best = k.name;
    }
  }
  if (bd <= std::max<std::size_t>(3, name.size() / 3)) return " (did you mean '" + std::string(best) + "'?)";
  return "";
}

struct Raw {
  std::optional<double> number;  ///< a TOML number
  std::optional<bool> boolean;
  std::string text;  ///< a TOML string, or the --set text
  bool is_string = false;
  std::string location;
};

void flatten(const toml::table& t, const std::string& prefix, const std::string& src, std::map<std::string, Raw>& out) {
  for (const auto& [k, node] : t) {
    const std::string name = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    const std::string loc = src + ":" + std::to_string(node.source().begin.line);
    if (const toml::table* sub = node.as_table()) {
      if (!find_key(name)) {  // a table: recurse
        bool any = false;
        for (const Key& key : schema())
          if (key.name.substr(0, name.size() + 1) == name + ".") any = true;
        if (!any) throw InputError(loc, "unknown table [" + name + "]" + did_you_mean(name));
        flatten(*sub, name, src, out);
        continue;
      }
    }
    const Key* key = find_key(name);
    if (!key) throw InputError(loc, "unknown key '" + name + "'" + did_you_mean(name));
    Raw r;
    r.location = loc;
    if (auto s = node.value<std::string>(); s && node.is_string()) {
      r.text = *s;
      r.is_string = true;
    } else if (node.is_integer()) {
      r.number = static_cast<double>(*node.value<std::int64_t>());
      r.text = format_significant(*r.number);
    } else if (node.is_floating_point()) {
      r.number = *node.value<double>();
      r.text = format_significant(*r.number);
    } else if (node.is_boolean()) {
      r.boolean = *node.value<bool>();
      r.text = *r.boolean ? "true" : "false";
    } else {
      throw InputError(loc, name + ": expected a number, string or boolean");
    }
    out[name] = r;
  }
}

struct Value {
  double number = 0;
  std::string text;
  std::string location;
};

Value convert(const Key& k, const Raw& r) {
  Value v;
  v.location = r.location;
  v.text = r.text;
  const std::string field = std::string(k.name) + " = " + r.text;
  switch (k.kind) {
    case Kind::string: {
      if (r.number || r.boolean) throw InputError(r.location, field + ": expected a string");
      if (!k.choices.empty()) {
        std::string c(k.choices);
        bool ok = false;
        std::size_t p = 0;
        while (p <= c.size()) {
          const std::size_t q = std::min(c.find('|', p), c.size());
          if (c.substr(p, q - p) == r.text) ok = true;
          p = q + 1;
        }
        if (!ok) throw InputError(r.location, field + ": must be one of " + c);
      }
      return v;
    }
    case Kind::boolean:
      if (r.boolean)
        v.number = *r.boolean;
      else if (r.text == "true")
        v.number = 1;
      else if (r.text == "false")
        v.number = 0;
      else
        throw InputError(r.location, field + ": expected true or false");
      return v;
    case Kind::integer: {
      if (r.number)
        v.number = *r.number;
      else {
        try {
          std::size_t used = 0;
          v.number = static_cast<double>(std::stoll(r.text, &used));
          if (used != r.text.size()) throw std::invalid_argument("trailing");
        } catch (const std::exception&) {
          throw InputError(r.location, field + ": expected an integer");
        }
      }
      if (v.number != std::floor(v.number)) throw InputError(r.location, field + ": expected an integer");
      break;
    }
    case Kind::quantity:
      if (r.boolean) throw InputError(r.location, field + ": expected a number");
      // A TOML number is SI (documented); a string is what the user typed, and "60" for a
      // pressure is ambiguous (Pa? kPa?): a string needs its unit, as on the command line.
      v.number =
          r.number ? *r.number : parse_quantity(r.text, k.dim, r.location + ": " + std::string(k.name), r.is_string);
      break;
  }
  const bool below = k.lo_open ? !(v.number > k.lo) : !(v.number >= k.lo);
  const bool above = k.hi_open ? !(v.number < k.hi) : !(v.number <= k.hi);
  if (below || above) {
    std::string unit = k.kind == Kind::quantity && k.dim != Dim::dimensionless ? " " + std::string(si_unit(k.dim)) : "";
    std::string why;
    if (k.lo == k.hi)
      why = "must be " + format_significant(k.lo) + unit;
    else if (below)
      why = std::string("must be ") + (k.lo_open ? "> " : ">= ") + format_significant(k.lo) + unit;
    else
      why = std::string("must be ") + (k.hi_open ? "< " : "<= ") + format_significant(k.hi) + unit;
    throw InputError(r.location, field + ": " + why + " (" + std::string(k.doc) + ")");
  }
  return v;
}

std::string canonical_text(const Key& k, const Value& val) {
  if (k.kind == Kind::string) return val.text;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", val.number);
  return buf;
}

}  // namespace

std::string Scene::location(const std::string& key) const {
  auto it = locations.find(key);
  return it == locations.end() ? source : it->second;
}

namespace {

/// --set key=value overrides into the raw values (their errors name --set).
void apply_overrides(const std::vector<std::string>& overrides, std::map<std::string, Raw>& raw) {
  for (const std::string& o : overrides) {
    const std::size_t eq = o.find('=');
    if (eq == std::string::npos) throw InputError("--set", "'" + o + "': expected key=value");
    std::string key = o.substr(0, eq), val = o.substr(eq + 1);
    auto trim = [](std::string& s) {
      while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.erase(s.begin());
      while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
    };
    trim(key);
    trim(val);
    if (val.size() >= 2 && (val.front() == '"' || val.front() == '\'') && val.back() == val.front())
      val = val.substr(1, val.size() - 2);
    if (!find_key(key)) throw InputError("--set", "unknown key '" + key + "'" + did_you_mean(key));
    Raw r;
    r.text = val;
    r.is_string = true;
    r.location = "--set";
    raw[key] = r;
  }
}

/// Every schema key's value: given (file or --set), its default, or an error for a required one.
std::map<std::string, Value> resolve(const std::map<std::string, Raw>& raw, const toml::table& root,
                                     const std::string& source) {
  std::map<std::string, Value> v;
  for (const Key& k : schema()) {
    const auto it = raw.find(std::string(k.name));
    if (it != raw.end()) {
      v[std::string(k.name)] = convert(k, it->second);
    } else if (k.def) {
      Raw r;
      r.text = std::string(*k.def);
      r.location = source;
      v[std::string(k.name)] = convert(k, r);
    } else {
      // point at the table the key belongs in, if the file has it
      std::string table(k.name.substr(0, k.name.rfind('.') == std::string_view::npos ? 0 : k.name.rfind('.')));
      std::string loc = source;
      if (!table.empty()) {
        if (const toml::node* n = root.at_path(table).node())
          loc = source + ":" + std::to_string(n->source().begin.line);
      }
      throw InputError(loc, "missing required key '" + std::string(k.name) + "' (" + std::string(k.doc) + ")");
    }
  }
  return v;
}

/// The typed scene fields from the resolved values.
void fill_scene(Scene& s, const std::map<std::string, Value>& v) {
  auto num = [&](const char* k) { return v.at(k).number; };
  auto str = [&](const char* k) { return v.at(k).text; };
  auto i64 = [&](const char* k) { return static_cast<std::int64_t>(v.at(k).number); };
  s.name = str("name");
  s.seed = static_cast<std::uint64_t>(num("seed"));
  s.height = num("sample.height");
  s.diameter = num("sample.diameter");
  s.count = i64("grains.count");
  s.void_ratio = num("grains.void_ratio");
  s.d50 = num("grains.d50");
  s.cu = num("grains.cu");
  s.density = num("grains.density");
  s.mass_scaling = num("grains.mass_scaling");
  s.placement_scale = num("grains.placement_scale");
  s.growth_steps = i64("grains.growth_steps");
  s.compaction_stress = num("grains.compaction_stress");
  s.handover_stress_ratio = num("grains.handover_stress_ratio");
  auto mat = [&](const std::string& p) {
    ContactMaterial m;
    m.table = p;
    m.youngs_modulus = v.at(p + ".youngs_modulus").number;
    m.poisson_ratio = v.at(p + ".poisson_ratio").number;
    m.friction = v.at(p + ".friction").number;
    m.restitution = v.at(p + ".restitution").number;
    contact::for_each_law([&](auto t) {
      for (const LawKey& lk : decltype(t)::type::keys)
        m.values[std::string(lk.leaf)] = v.at(p + "." + std::string(lk.leaf)).number;
    });
    return m;
  };
  s.contact_law = str("contact.law");
  s.grain_grain = mat("materials.grain_grain");
  s.grain_platen = mat("materials.grain_platen");
  s.grain_membrane = mat("materials.grain_membrane");
  s.local_damping = num("damping.local");
  s.lateral_model = str("lateral.model");
  s.wall_servo_gain = num("lateral.servo_gain");
  s.wall_max_velocity = num("lateral.max_velocity");
  if (lateral_boundary_model(s.lateral_model, s.location("lateral.model")).membrane) s.membrane.model = s.lateral_model;
  s.membrane.youngs_modulus = num("membrane.youngs_modulus");
  s.membrane.poisson_ratio = num("membrane.poisson_ratio");
  s.membrane.thickness = num("membrane.thickness");
  s.membrane.density = num("membrane.density");
  s.membrane.mass_scaling = num("membrane.mass_scaling");
  // Faceted layers and bonded rings are separate keys: a scene with the faceted 12 layers
  // switched to the bonded lattice by --set lateral.model=bonded got 12 rings, gaps wider than
  // the grains, and lost grains as soon as the lattice was put on.
  s.membrane.layers = static_cast<int>(num("membrane.layers"));
  s.membrane.rings = static_cast<int>(num("membrane.rings"));
  s.membrane.nodes_per_layer = static_cast<int>(num("membrane.nodes_per_layer"));
  s.membrane.sphere_radius = num("membrane.sphere_radius");
  s.membrane.arrangement = str("membrane.arrangement");
  s.membrane.local_damping = num("membrane.local_damping");
  s.membrane.stop_on_escape = num("membrane.stop_on_escape") != 0;
  s.membrane.self_restitution = s.grain_membrane.restitution;
  s.confining_pressure = num("loading.confining_pressure");
  s.ramp_time = num("loading.ramp_time");
  s.equilibrium_tolerance = num("loading.equilibrium_tolerance");
  s.pressure_tolerance = num("loading.pressure_tolerance");
  s.resultant_tolerance = num("loading.resultant_tolerance");
  s.max_consolidation_steps = i64("loading.max_consolidation_steps");
  s.shear_velocity = num("loading.shear_velocity");
  s.target_axial_strain = num("loading.target_axial_strain");
  s.platen_servo_gain = num("loading.platen_servo_gain");
  s.platen_max_velocity = num("loading.platen_max_velocity");
  s.output_every_steps = i64("output.every_steps");
  s.output_every_strain = num("output.every_strain");
  s.timestep_safety = num("numerics.timestep_safety");
  s.timestep = num("numerics.timestep");
  s.skin = num("numerics.skin");
  if (s.skin == 0) s.skin = 0.15 * s.d50;
  s.threads = i64("numerics.threads");
  s.check_every = i64("numerics.check_every");
}

}  // namespace

Scene parse_scene(std::string_view text, const std::string& source, const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::string d(e.description());
    if (d.find("redefin") != std::string::npos) d = "duplicate key: " + d;
    throw InputError(source + ":" + std::to_string(e.source().begin.line), d);
  }
  std::map<std::string, Raw> raw;
  flatten(root, "", source, raw);
  apply_overrides(overrides, raw);
  const std::map<std::string, Value> v = resolve(raw, root, source);
  Scene s;
  s.source = source;
  s.text = std::string(text);
  for (const auto& [k, val] : v) s.locations[k] = val.location;
  for (const Key& k : schema())  // canonical values: equal strings <=> the same scene
    s.canonical[std::string(k.name)] = canonical_text(k, v.at(std::string(k.name)));
  fill_scene(s, v);
  // cross-key checks
  if (s.d50 * 1.7 > s.diameter)
    throw InputError(s.location("grains.d50"),
                     "grains.d50: larger than the sample diameter / 1.7 (no room for grains)");
  return s;
}

Scene load_scene(const std::filesystem::path& path, const std::vector<std::string>& overrides) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path.string(), "no such scene file");
  if (std::filesystem::is_directory(path, ec))
    throw InputError(path.string(), "is a directory, expected a scene file (TOML)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), std::string("cannot read the scene file: ") + std::strerror(errno));
  std::stringstream ss;
  ss << in.rdbuf();
  if (ss.str().find_first_not_of(" \t\r\n") == std::string::npos)
    throw InputError(path.string(), "empty scene file (triaxkit simulate --print-schema lists the keys)");
  return parse_scene(ss.str(), path.string(), overrides);
}

std::optional<std::string> canonical_default(const std::string& key) {
  const Key* k = find_key(key);
  if (!k || !k->def) return std::nullopt;
  Raw r;
  r.text = std::string(*k->def);
  const Value v = convert(*k, r);
  return canonical_text(*k, v);
}

std::string scene_schema_text() {
  std::ostringstream o;
  o << "# triaxkit scene schema: key [unit] range (default) -- doc\n";
  for (const Key& k : schema()) {
    o << k.name;
    if (k.kind == Kind::quantity)
      o << " [" << si_unit(k.dim) << "]";
    else if (k.kind == Kind::integer)
      o << " [integer]";
    else if (k.kind == Kind::boolean)
      o << " [bool]";
    else
      o << " [string]";
    if (k.kind == Kind::string && !k.choices.empty())
      o << " one of " << k.choices;
    else if (k.kind != Kind::string && k.kind != Kind::boolean) {
      o << " " << (k.lo_open ? "(" : "[") << format_significant(k.lo) << ", "
        << (k.hi == kInf ? "inf" : format_significant(k.hi)) << (k.hi_open || k.hi == kInf ? ")" : "]");
    }
    o << (k.def ? " (default " + std::string(*k.def) + ")" : " (required)") << " -- " << k.doc << "\n";
  }
  return o.str();
}

}  // namespace tx::sim
