#include "sim/clump/clump_library.hpp"

#include <fstream>
#include <iomanip>
#include <ostream>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "core/error.hpp"

namespace tx::sim::clump {

void write_clump_library(std::ostream& out, const std::vector<LibraryEntry>& entries, const std::string& comment) {
  out << comment << "format = \"triaxkit-clumps\"\nversion = 1\nlength_unit = \"d_eq\"\n" << std::setprecision(17);
  for (const LibraryEntry& e : entries) {
    const ClumpTemplate& t = e.shape;
    out << "\n[[template]]\nname = \"" << t.name << "\"\nvolume = " << t.volume << "\ninertia = [" << t.inertia[0]
        << ", " << t.inertia[1] << ", " << t.inertia[2] << "]\nmembers = [\n";
    for (const Member& m : t.members)
      out << "  [" << m.centre[0] << ", " << m.centre[1] << ", " << m.centre[2] << ", " << m.radius << "],\n";
    out << "]\n";
    if (e.has_recipe) {
      const ShapeRecipe& r = e.recipe;
      out << std::setprecision(6) << "[template.recipe]\nelongation = " << r.elongation
          << "\nflakiness = " << r.flakiness << "\nhull_points = " << r.hull_points
          << "\nmin_radius_ratio = " << r.min_radius_ratio << "\nmax_members = " << r.max_members
          << "\ngrid = " << r.grid << "\nseed = " << r.seed << "\n"
          << std::setprecision(17);
    }
    if (e.has_stats) {
      const ShapeStats& s = e.stats;
      out << std::setprecision(6) << "[template.stats]\nelongation = " << s.elongation
          << "\nflakiness = " << s.flakiness << "\nconvexity = " << s.convexity
          << "\nhull_sphericity = " << s.hull_sphericity << "\nmembers = " << s.members
          << "\nquadrature_error = " << s.quadrature_error << "\n"
          << std::setprecision(17);
    }
  }
}

namespace {

struct Reader {
  std::string source;
  std::string at(const toml::node& n) const { return source + ":" + std::to_string(n.source().begin.line); }
  [[noreturn]] void fail(const toml::node& n, const std::string& msg) const { throw InputError(at(n), msg); }
  void only(const toml::table& t, const std::set<std::string>& keys, const std::string& where) const {
    for (const auto& [k, v] : t)
      if (!keys.count(std::string(k.str()))) fail(v, "unknown key '" + std::string(k.str()) + "' in " + where);
  }
  const toml::node& need(const toml::table& t, const std::string& key, const std::string& where) const {
    const toml::node* n = t.get(key);
    if (!n) fail(t, where + ": missing '" + key + "'");
    return *n;
  }
  double number(const toml::node& n, const std::string& field) const {
    if (const auto v = n.value<double>()) return *v;
    fail(n, field + ": not a number");
  }
  double positive(const toml::table& t, const std::string& key, const std::string& where) const {
    const toml::node& n = need(t, key, where);
    const double v = number(n, where + "." + key);
    if (!(v > 0) || !std::isfinite(v)) fail(n, where + "." + key + " = " + std::to_string(v) + ": must be > 0");
    return v;
  }
  ClumpTemplate shape(const toml::table& t, const std::string& where) const;
  void extras(const toml::table& t, const std::string& where, LibraryEntry& e) const;
};

ClumpTemplate Reader::shape(const toml::table& t, const std::string& where) const {
  ClumpTemplate c;
  const toml::node& name = need(t, "name", where);
  if (!name.is_string()) fail(name, where + ".name: not a string");
  c.name = *name.value<std::string>();
  const std::string w = where + " '" + c.name + "'";
  c.volume = positive(t, "volume", w);
  const toml::node& in = need(t, "inertia", w);
  const toml::array* ia = in.as_array();
  if (!ia || ia->size() != 3) fail(in, w + ".inertia: needs 3 numbers");
  for (int k = 0; k < 3; ++k) c.inertia[k] = number(*ia->get(static_cast<std::size_t>(k)), w + ".inertia");
  if (!(c.inertia[0] > 0 && c.inertia[0] <= c.inertia[1] && c.inertia[1] <= c.inertia[2]))
    fail(in, w + ".inertia: must be positive and ascending (principal moments)");
  const toml::node& mn = need(t, "members", w);
  const toml::array* ma = mn.as_array();
  if (!ma || ma->empty()) fail(mn, w + ".members: needs at least one [x, y, z, r]");
  for (std::size_t i = 0; i < ma->size(); ++i) {
    const toml::node& row = *ma->get(i);
    const toml::array* r = row.as_array();
    const std::string f = w + ".members[" + std::to_string(i) + "]";
    if (!r || r->size() != 4) fail(row, f + ": needs [x, y, z, r]");
    Member m;
    for (int k = 0; k < 3; ++k) m.centre[k] = number(*r->get(static_cast<std::size_t>(k)), f);
    m.radius = number(*r->get(3), f);
    if (!(m.radius > 0) || !std::isfinite(m.radius) || !m.centre.allFinite())
      fail(row, f + ": radius must be > 0, all finite (r = " + std::to_string(m.radius) + ")");
    c.members.push_back(m);
  }
  return c;
}

void Reader::extras(const toml::table& t, const std::string& where, LibraryEntry& e) const {
  const auto num = [&](const toml::table& s, const char* key, const std::string& w) {
    return number(need(s, key, w), w + "." + key);
  };
  if (const toml::node* r = t.get("recipe")) {
    const toml::table* s = r->as_table();
    if (!s) fail(*r, where + ".recipe: not a table");
    const std::string w = where + ".recipe";
    only(*s, {"elongation", "flakiness", "hull_points", "min_radius_ratio", "max_members", "grid", "seed"}, w);
    e.has_recipe = true;
    e.recipe = {num(*s, "elongation", w),
                num(*s, "flakiness", w),
                static_cast<int>(num(*s, "hull_points", w)),
                num(*s, "min_radius_ratio", w),
                static_cast<int>(num(*s, "max_members", w)),
                static_cast<int>(num(*s, "grid", w)),
                static_cast<std::uint64_t>(num(*s, "seed", w))};
  }
  if (const toml::node* r = t.get("stats")) {
    const toml::table* s = r->as_table();
    if (!s) fail(*r, where + ".stats: not a table");
    const std::string w = where + ".stats";
    only(*s, {"elongation", "flakiness", "convexity", "hull_sphericity", "members", "quadrature_error"}, w);
    e.has_stats = true;
    e.stats = {num(*s, "elongation", w),
               num(*s, "flakiness", w),
               num(*s, "convexity", w),
               num(*s, "hull_sphericity", w),
               static_cast<int>(num(*s, "members", w)),
               num(*s, "quadrature_error", w)};
  }
}

}  // namespace

std::vector<LibraryEntry> parse_clump_library(const std::string& text, const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(source + ":" + std::to_string(e.source().begin.line), std::string(e.description()));
  }
  const Reader rd{source};
  rd.only(root, {"format", "version", "length_unit", "template"}, "the clump library");
  const toml::node& fmt = rd.need(root, "format", "the clump library");
  if (fmt.value<std::string>() != std::string("triaxkit-clumps")) rd.fail(fmt, "format: must be \"triaxkit-clumps\"");
  const toml::node& ver = rd.need(root, "version", "the clump library");
  if (ver.value<int64_t>() != int64_t{1}) rd.fail(ver, "version: only version 1 is known");
  const toml::node& unit = rd.need(root, "length_unit", "the clump library");
  if (unit.value<std::string>() != std::string("d_eq")) rd.fail(unit, "length_unit: must be \"d_eq\"");
  const toml::node& tn = rd.need(root, "template", "the clump library");
  const toml::array* ta = tn.as_array();
  if (!ta || ta->empty()) rd.fail(tn, "template: needs at least one [[template]]");
  std::vector<LibraryEntry> out;
  for (std::size_t i = 0; i < ta->size(); ++i) {
    const toml::table* t = ta->get(i)->as_table();
    const std::string where = "template[" + std::to_string(i) + "]";
    if (!t) rd.fail(*ta->get(i), where + ": not a table");
    rd.only(*t, {"name", "volume", "inertia", "members", "recipe", "stats"}, where);
    LibraryEntry e;
    e.shape = rd.shape(*t, where);
    rd.extras(*t, where, e);
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<LibraryEntry> read_clump_library(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "cannot open the clump library");
  std::ostringstream s;
  s << in.rdbuf();
  return parse_clump_library(s.str(), path);
}

}  // namespace tx::sim::clump
