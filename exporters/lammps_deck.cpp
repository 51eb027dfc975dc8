#include "exporters/lammps_deck.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "exporters/lammps_contact.hpp"
#include "sim/contact/hertz_mindlin.hpp"

namespace tx::exporters {

namespace {

/// A deck under construction: lines, and comment-aligned `variable` definitions.
class Deck {
 public:
  Deck& line(const std::string& s = "") {
    out_ << s << "\n";
    return *this;
  }
  Deck& comment(const std::string& s) { return line("# " + s); }
  Deck& section(const std::string& title) {
    line();
    std::string bar = "# ---------------------------------------------------------------- " + title;
    return line(bar);
  }
  /// variable NAME equal VALUE   # comment
  Deck& var(const std::string& name, const std::string& value, const std::string& note = "") {
    std::string s = "variable " + name;
    s.resize(std::max<std::size_t>(s.size() + 1, 24), ' ');
    s += "equal " + value;
    if (!note.empty()) {
      s.resize(std::max<std::size_t>(s.size() + 1, 56), ' ');
      s += "# " + note;
    }
    return line(s);
  }
  /// variable NAME index VALUE   # comment (index style: `lmp -var NAME V` overrides it)
  Deck& index(const std::string& name, const std::string& value, const std::string& note) {
    std::string s = "variable " + name;
    s.resize(std::max<std::size_t>(s.size() + 1, 24), ' ');
    s += "index " + value;
    s.resize(std::max<std::size_t>(s.size() + 1, 56), ' ');
    return line(s + "# " + note);
  }
  std::string str() const { return out_.str(); }

 private:
  std::ostringstream out_;
};

/// clamp(x, -m, m) as an equal-style formula (no min/max functions in LAMMPS' formulas).
std::string clamp(const std::string& x, const std::string& m) {
  return "(" + x + "*(abs(" + x + ")<=" + m + ")+" + m + "*(" + x + ">" + m + ")-" + m + "*(" + x + "<-" + m + "))";
}

/// Steps between servo updates: one time constant of the faster servo, 1/gain steps (PFC-style
/// servo: a step corrects the fraction gain of the force error). A held update lags a moving wall
/// by N gain/gain_N times the per-step servo's force error (1.33 at N = 2, gain 0.5; measured on
/// tiny_rigid's stiff wall: 0.92 % of p against 0.61 %, and 6.4 % at N = 20).
int servo_update_steps(const sim::Scene& s) {
  const double g = std::max(s.platen_servo_gain, s.wall_servo_gain);
  return g > 0 ? std::max(1, static_cast<int>(std::lround(1.0 / g))) : 1;
}

/// Steps between Cundall damping kicks: those that fit in one critical timestep.
int damping_kick_steps(const ExportState& st) {
  if (!(st.timestep > 0) || !(st.critical_timestep > 0)) return 1;
  return std::max(1, static_cast<int>(std::floor(st.critical_timestep / st.timestep * (1 + 1e-9))));
}

/// The largest kick interval N with alpha N < 1 (a kick never reverses a force it damps).
int damping_kick_cap(double alpha) { return alpha > 0 ? std::max(1, static_cast<int>(std::ceil(1.0 / alpha)) - 1) : 1; }

/// Writes the deck section by section (the members are what several sections share).
class DeckWriter {
 public:
  DeckWriter(const sim::Scene& scene, const ExportState& state, const DeckLayout& layout,
             std::vector<std::string>& notes_out)
      : s(scene), st(state), L(layout), notes(notes_out) {
    bonded = st.membrane.has_value();
    generate = st.generate;
    mem_start = bonded && st.membrane->on_at_start;
    servo_container = bonded && !mem_start;  // the membrane is put on after the first consolidation
    id_c = std::to_string(L.servo_cylinder);
    id_b = std::to_string(L.servo_bottom);
    id_t = std::to_string(L.servo_top);
    contact_laws();
  }

  std::string write() {
    header();
    parameters();
    system_and_laws();
    if (bonded) membrane_groups();
    boundary_state();
    damping_and_first_walls();
    servo_sums();
    diagnostics();
    if (bonded) membrane_pressure();
    output_setup();
    if (generate) generation_stage();
    consolidation_stage();
    if (servo_container) membrane_put_on();
    shear_stage();
    final_notes();
    return d.str();
  }

 private:
  const sim::Scene& s;
  const ExportState& st;
  const DeckLayout& L;
  std::vector<std::string>& notes;
  Deck d;
  bool bonded = false, generate = false, mem_start = false, servo_container = false;
  std::string id_c, id_b, id_t;
  std::string pair_args, pair_args_gen, platen_args, container_args, cylinder_args, cons_args;
  double kn_platen = 0, kn_cont = 0, kn_cyl = 0, alpha = 0, alpha_gen = 0;
  std::string mem_fill;  // group commands filling the membrane groups

  void contact_laws() {
    pair_args = pair_coeff_args(s.grain_grain, s.location("materials.grain_grain.restitution"));
    sim::ContactMaterial frictionless = s.grain_grain;
    frictionless.friction = 0;
    pair_args_gen = pair_coeff_args(frictionless, s.location("materials.grain_grain.restitution"));
    platen_args = wall_args(s.grain_grain, s.grain_platen, 1.0, false, "materials.grain_platen.restitution",
                            s.location("materials.grain_platen.restitution"));
    // the rigid lateral wall: the platen material as the generation container and the servo
    // container of a membrane scene; the boundary material as the scene's rigid servo cylinder.
    // Both are elastic (no damping), as triaxkit's rigid cylinder.
    container_args = wall_args(s.grain_grain, s.grain_platen, L.curvature_factor, true, "", "");
    cylinder_args = wall_args(s.grain_grain, s.grain_membrane, L.curvature_factor, true, "", "");
    // membrane scenes consolidate in the servo container (or with the membrane already on: the
    // container then stays parked), rigid scenes in their own cylinder
    cons_args = bonded ? container_args : cylinder_args;
    kn_platen = 4.0 / 3.0 *
                sim::effective_youngs(s.grain_grain.youngs_modulus, s.grain_grain.poisson_ratio,
                                      s.grain_platen.youngs_modulus, s.grain_platen.poisson_ratio);
    kn_cont = kn_platen * L.curvature_factor;
    kn_cyl = 4.0 / 3.0 *
             sim::effective_youngs(s.grain_grain.youngs_modulus, s.grain_grain.poisson_ratio,
                                   s.grain_membrane.youngs_modulus, s.grain_membrane.poisson_ratio) *
             L.curvature_factor;
    alpha = s.local_damping;
    alpha_gen = std::max(s.local_damping, 0.3);
  }

  void header() {
    d.comment("in.triaxkit -- LAMMPS input written by `triaxkit export lammps` for the scene '" + s.name + "'");
    d.comment("Start: " + st.source);
    d.comment("Run from this folder:   mpirun -np 2 lmp -in in.triaxkit    (one rank: lmp -in in.triaxkit)");
    d.comment("Then:                   triaxkit analyze .                   (V, H and p from triaxkit-lammps.toml)");
    d.comment("Needs LAMMPS 29Sep2021 or later with GRANULAR" + std::string(bonded ? " and MOLECULE." : "."));
    d.comment("SI units. Frames: every dump writes on the same steps (out/); the stage of a frame is the");
    d.comment("'stage' column of out/boundary.lammpstrj: 1 generation, 2 consolidation, 3 shear.");
    d.comment("The three servo atoms (type 2, ids " + id_c + " " + id_b + " " + id_t +
              ") carry the boundary: x of the first is the rigid");
    d.comment("wall's radius, z of the others the bottom and top platen faces; they interact with nothing.");
  }

  void parameters() {
    d.section("parameters (from scene.toml)");
    d.var("p", num(s.confining_pressure), "loading.confining_pressure [Pa]");
    d.var("ramp_time", num(s.ramp_time), "loading.ramp_time [s]");
    d.var("tol_p", num(s.pressure_tolerance), "loading.pressure_tolerance");
    d.var("tol_eq", num(s.equilibrium_tolerance), "loading.equilibrium_tolerance");
    d.var("tol_res", num(s.resultant_tolerance), "loading.resultant_tolerance");
    d.var("max_cons", std::to_string(s.max_consolidation_steps), "loading.max_consolidation_steps");
    d.var("vshear", num(s.shear_velocity), "loading.shear_velocity [m/s], bottom platen up");
    d.var("target", num(s.target_axial_strain), "loading.target_axial_strain");
    d.var("gain_p", num(s.platen_servo_gain), "loading.platen_servo_gain");
    d.var("vmax_p", num(s.platen_max_velocity), "loading.platen_max_velocity [m/s]");
    d.var("gain_w", num(s.wall_servo_gain), "lateral.servo_gain");
    d.var("vmax_w", num(s.wall_max_velocity), "lateral.max_velocity [m/s]");
    d.var("every_steps", std::to_string(s.output_every_steps), "output.every_steps");
    d.var("every_strain", num(s.output_every_strain > 0 ? s.output_every_strain : 0),
          "output.every_strain (0: every_steps)");
    d.var("check", std::to_string(s.check_every), "numerics.check_every");
    d.var("alpha", num(alpha), "damping.local (Cundall, on forces)");
    if (generate) {
      d.var("growth_steps", std::to_string(s.growth_steps), "grains.growth_steps");
      d.var("f0", num(st.placement_factor), "grains.placement_scale");
      d.var("rho", num(s.density * s.mass_scaling), "grains.density x grains.mass_scaling [kg/m3]");
    }
    if (bonded) d.var("alpha_m", num(s.membrane.local_damping), "membrane.local_damping");
    d.var("rimw", num(L.rim_width), "[m] grains within this of a wall are summed for its servo");
    d.index("servo_every", std::to_string(servo_update_steps(s)),
            "steps between servo updates (1/gain of the faster servo); 1: every step");
    d.index("damp_every", std::to_string(damping_kick_steps(st)),
            "steps between damping kicks (one critical timestep); 1: every step");
  }

  void system_and_laws() {
    d.section("system");
    d.line("units           si");
    std::string style = generate ? "sphere 1" : "sphere";
    if (bonded) style = "hybrid " + style + " bond";
    d.line("atom_style      " + style);
    d.line("atom_modify     map array");
    d.line("boundary        f f f");
    d.line("newton          off");
    d.line("comm_modify     vel yes");
    d.line("read_data       grains.data");
    d.line("group           grains type 1");
    d.line("group           servo type 2");
    d.line("group           s_cyl id " + id_c);
    d.line("group           s_bot id " + id_b);
    d.line("group           s_top id " + id_t);
    d.line("pair_style      granular");
    d.line("pair_coeff      * * " + (generate ? pair_args_gen : pair_args));
    if (bonded) {
      const double e_gm = sim::effective_youngs(s.grain_grain.youngs_modulus, s.grain_grain.poisson_ratio,
                                                s.grain_membrane.youngs_modulus, s.grain_membrane.poisson_ratio);
      const LammpsDamping dm = lammps_damping(s.grain_membrane.restitution, "materials.grain_membrane.restitution",
                                              s.location("materials.grain_membrane.restitution"));
      d.line("pair_coeff      1 3 hertz " + num(4.0 / 3.0 * e_gm) + " " + num(dm.coefficient) +
             " tangential linear_nohistory 0 0 damping " + dm.model + " limit_damping");
      d.line("pair_coeff      3 3 hertz/material " + num(s.membrane.youngs_modulus) + " 0 " +
             num(s.membrane.poisson_ratio) + " tangential linear_nohistory 0 0 damping velocity limit_damping");
      d.line("bond_style      harmonic");
      for (std::size_t t = 0; t < L.bond_type_rest.size(); ++t)
        d.line("bond_coeff      " + std::to_string(t + 1) + " " + num(0.5 * st.membrane->normal_stiffness) + " " +
               num(L.bond_type_rest[t]));
      d.line("special_bonds   lj 0 1 1");
    }
    d.line("neighbor        " + num(s.skin) + " bin");
    d.line(std::string("neigh_modify    delay 0 every 1 check yes exclude type 1 2 exclude type 2 2") +
           (bonded ? " exclude type 2 3" : ""));
    d.var("dt", num(st.timestep),
          "[s] " + num(st.timestep / st.critical_timestep) + " x critical (" + st.critical_pair + ")");
    d.line("timestep        ${dt}");
    d.line("fix             integ grains nve/sphere");
    if (generate) {
      d.comment("grains start at f0 x their size: fix adapt scales the data file's diameters (masses stay)");
    }
  }

  /// membrane.data: bottom ring, top ring, free spheres (ids from membrane_first on)
  void membrane_groups() {
    const MembraneExport& m = *st.membrane;
    std::int64_t nb = 0, nt = 0;
    for (std::int8_t r : m.ring) {
      if (r == 0)
        ++nb;
      else if (r == 1)
        ++nt;
    }
    const std::int64_t f0 = L.membrane_first, n = static_cast<std::int64_t>(m.radius.size());
    auto range = [](std::int64_t a, std::int64_t b) { return std::to_string(a) + ":" + std::to_string(b); };
    d.comment("membrane spheres (type 3): groups filled when membrane.data is read");
    d.line("group           mem type 3");
    d.line("group           mem_bot empty");
    d.line("group           mem_top empty");
    d.line("group           memfree empty");
    d.line("fix             pa all property/atom d_pa");
    const std::string fill = "group           mem_bot id " + range(f0, f0 + nb - 1) + "\ngroup           mem_top id " +
                             range(f0 + nb, f0 + nb + nt - 1) + "\ngroup           memfree id " +
                             range(f0 + nb + nt, f0 + n - 1);
    mem_fill = fill;
    if (mem_start) {
      d.line("read_data       membrane.data add append group mem fix pa NULL PressureAreas");
      d.line(fill);
    }
    d.line("fix             integm memfree nve/sphere");
    d.line("fix             mring_b mem_bot move variable NULL NULL NULL NULL NULL v_vbot");
    d.line("fix             mring_t mem_top move variable NULL NULL NULL NULL NULL v_vtop");
  }

  void boundary_state() {
    d.section("boundary state: servo atoms moved by velocity (x += v dt each step)");
    d.var("R", "x[" + id_c + "]", "rigid lateral wall radius [m]");
    d.var("zb", "z[" + id_b + "]", "bottom platen face [m]");
    d.var("zt", "z[" + id_t + "]", "top platen face [m]");
    d.var("H", "v_zt-v_zb");
    d.var("dzb", "v_zb-" + num(st.bottom_z));
    d.var("dzt", "v_zt-" + num(st.top_z));
    d.line("variable        vcyl atom 0");
    d.var("vbot", "0");
    d.line("variable        vtop atom 0");
    d.line("fix             mcyl s_cyl move variable NULL NULL NULL v_vcyl NULL NULL");
    d.line("fix             mbot s_bot move variable NULL NULL NULL NULL NULL v_vbot");
    d.line("fix             mtop s_top move variable NULL NULL NULL NULL NULL v_vtop");
    d.line("region          rbot plane 0 0 " + num(st.bottom_z) + " 0 0 1 side in move NULL NULL v_dzb");
    d.line("region          rtop plane 0 0 " + num(st.top_z) + " 0 0 -1 side in move NULL NULL v_dzt");
    d.line("region          rcyl cylinder z 0 0 v_R " + num(L.box[4]) + " " + num(L.box[5]) + " side in open 1 open 2");
    d.var("stage", generate ? "1" : "2");
    d.var("pnow", "0", "pressure applied now [Pa]");
    d.var("eps", "0", "axial strain 1 - H/H0 of the shear");
  }

  // Walls. LAMMPS 29Sep2021 converts a wall's tsuji coefficient again at every run's init
  // (fix_wall_gran.cpp init()): the walls are defined afresh before each run.
  void walls(const std::string& cyl_args, double stage_alpha, bool first, bool membrane_on) {
    const bool damping = stage_alpha > 0;
    d.comment("walls, then the force record and the local damping, in this order (post_force order); defined");
    d.comment("afresh before each run: LAMMPS 29Sep2021 re-converts a wall's tsuji coefficient at every run");
    if (!first) {
      d.line("unfix           wb");
      d.line("unfix           wt");
      d.line("unfix           wc");
      d.line("unfix           fc");
      d.line("if \"${has_damp} > 0\" then \"unfix dmp\"");
      if (bonded) d.line("if \"${has_mem} > 0\" then \"unfix pres\" \"unfix fcm\" \"unfix dmpm\"");
    }
    d.line("fix             wb grains wall/gran/region " + platen_args + " region rbot contacts");
    d.line("fix             wt grains wall/gran/region " + platen_args + " region rtop contacts");
    d.line("fix             wc grains wall/gran/region " + cyl_args + " region rcyl contacts");
    if (membrane_on) d.line("fix             pres memfree addforce v_pfx v_pfy 0.0");
    d.line("fix             fc grains store/force");
    if (membrane_on) d.line("fix             fcm mem store/force");
    if (damping) {
      const std::string cap = std::to_string(damping_kick_cap(stage_alpha));
      d.var("dmp_n", "$(v_damp_every*(v_damp_every<=" + cap + ")+" + cap + "*(v_damp_every>" + cap + "))",
            "damp_every, at most " + cap + " (alpha x dmp_n < 1)");
      d.line("fix             dmp grains addforce v_dfx v_dfy v_dfz every ${dmp_n}");
    }
    if (membrane_on) d.line("fix             dmpm memfree addforce v_mfx v_mfy v_mfz");
    d.var("has_damp", damping ? "1" : "0");
    if (bonded) d.var("has_mem", membrane_on ? "1" : "0");
  }

  void damping_and_first_walls() {
    d.section("per-atom quantities");
    d.comment(
        "Cundall local damping F - alpha |F| sgn(v) per component (forces only: LAMMPS has no per-atom torque fix),");
    d.comment("as a kick of dmp_n x that force every dmp_n steps: the same impulse, evaluated dmp_n times less often");
    d.line("variable        dfx atom -v_alpha*v_dmp_n*abs(fx)*((vx>0)-(vx<0))");
    d.line("variable        dfy atom -v_alpha*v_dmp_n*abs(fy)*((vy>0)-(vy<0))");
    d.line("variable        dfz atom -v_alpha*v_dmp_n*abs(fz)*((vz>0)-(vz<0))");
    if (bonded) {
      d.line("variable        pfx atom 0");  // redefined in the membrane section
      d.line("variable        pfy atom 0");
      d.line("variable        mfx atom 0");
      d.line("variable        mfy atom 0");
      d.line("variable        mfz atom 0");
    }
    // the walls of the first stage (later stages define them afresh)
    walls(generate ? container_args : (bonded ? container_args : cylinder_args), generate ? alpha_gen : alpha, true,
          mem_start);
  }

  void servo_sums() {
    d.comment("servo sums over the grains near each wall (dynamic groups, updated every 50 steps)");
    d.line("variable        in_c atom sqrt(x*x+y*y)>v_R-v_rimw");
    d.line("variable        in_t atom z>v_zt-v_rimw");
    d.line("variable        in_b atom z<v_zb+v_rimw");
    d.line("group           rim_c dynamic grains var in_c every 50");
    d.line("group           rim_t dynamic grains var in_t every 50");
    d.line("group           rim_b dynamic grains var in_b every 50");
    d.var("kn_c", num(generate || bonded ? kn_cont : kn_cyl), "k_n of the lateral wall now [Pa]");
    d.var("kn_p", num(kn_platen), "k_n of the platens [Pa]");
    d.comment("radial force of a wall contact, and its Hertz stiffness 3/2 (k_n^2 R_eff)^(1/3) F^(1/3)");
    d.comment("(R_eff = 2 r R/(2R - r) as LAMMPS takes it for a cylinder, r = f_wc[8])");
    d.line("variable        fr_c atom f_wc[1]*sqrt(f_wc[2]^2+f_wc[3]^2)");
    d.line("variable        k_c atom 1.5*(v_kn_c^2*2*f_wc[8]*v_R/(2*v_R-f_wc[8]))^(1/3)*v_fr_c^(1/3)");
    d.line("variable        fz_t atom -f_wt[4]");
    d.line("variable        k_t atom 1.5*(v_kn_p^2*f_wt[8])^(1/3)*abs(f_wt[4])^(1/3)");
    d.line("compute         sum_c rim_c reduce sum v_fr_c v_k_c");
    d.line("compute         sum_t rim_t reduce sum f_wt[2] f_wt[3] v_fz_t v_k_t");
    d.line("compute         sum_b rim_b reduce sum f_wb[2] f_wb[3] f_wb[4]");
    d.var("Fr", "c_sum_c[1]", "radial force of the grains on the lateral wall [N]");
    d.var("Kr", "c_sum_c[2]");
    d.var("Ft", "c_sum_t[3]", "axial force of the grains on the top platen [N]");
    d.var("Kt", "c_sum_t[4]");
    d.var("pw", "v_Fr/(2*PI*v_R*v_H)", "lateral wall pressure [Pa]");
    if (bonded) {
      // O-ring force on the top platen: the total (pre-damping) force on the attached top spheres
      d.line("compute         oring_t mem_top reduce sum f_fcm[3]");
      d.line("variable        rho_m atom sqrt(x*x+y*y)");
      d.line("compute         rm mem reduce ave v_rho_m");
      d.var("Rmem", "c_rm-" + num(st.membrane->radius.size() ? st.membrane->radius[0] : 0.0),
            "membrane mean radius (inner side) [m]");
      d.var("Rlat", "v_has_mem*v_Rmem+(1-v_has_mem)*v_R", "lateral radius now [m]");
      d.var("Ftop", "v_Ft+v_has_mem*c_oring_t", "axial force on the top platen (grains + membrane) [N]");
    } else {
      d.var("Rlat", "v_R", "lateral radius now [m]");
      d.var("Ftop", "v_Ft", "axial force on the top platen [N]");
    }
    d.var("stop", "v_Ftop/(PI*v_Rlat^2)", "top platen stress [Pa]");
    d.var("smean", "(2*v_pw+(v_Ft+c_sum_b[3])/(2*PI*v_R^2))/3", "mean stress of the packing [Pa]");
    d.comment("servo (PFC style): v = gain (F - F_target)/(K dt), clamped to the largest speed; without contact:");
    d.comment("inwards at the largest speed. Evaluated every servo_every = N steps at a step's end (fix sv: every");
    d.comment("atom keeps a copy, so the moves read their own, no MPI reduction per step) and held for the next N");
    d.comment("steps: the correction of N per-step updates, gain_N = 1 - (1 - gain)^N of the error, over N steps");
    d.var("gN_w", "$(1-(1-v_gain_w)^v_servo_every)");
    d.var("gN_p", "$(1-(1-v_gain_p)^v_servo_every)");
    d.var("vw_raw", "v_gN_w*(c_sum_c[1]-v_pnow*2*PI*v_R*v_H)/((c_sum_c[2]+(c_sum_c[2]==0))*v_servo_every*dt)");
    d.var("kw_on", "c_sum_c[2]>0");
    d.var("vt_raw", "v_gN_p*(v_Ftop-v_pnow*PI*v_Rlat^2)/((c_sum_t[4]+(c_sum_t[4]==0))*v_servo_every*dt)");
    d.var("kt_on", "c_sum_t[4]>0");
    d.line("variable        sv_w atom v_kw_on*" + clamp("v_vw_raw", "v_vmax_w") + "-(1-v_kw_on)*v_vmax_w");
    d.line("variable        sv_t atom v_kt_on*" + clamp("v_vt_raw", "v_vmax_p") + "-(1-v_kt_on)*v_vmax_p");
    d.line("fix             sv all store/state ${servo_every} v_sv_w v_sv_t");
  }

  void diagnostics() {
    d.comment("unbalanced-force ratio: mean |F| of the grains (before damping) over the mean normal contact force");
    d.line("compute         pl grains pair/local dist force fx fy fz p1 p2 p3 p4 p10 p11 p12 cutoff radius");
    d.line("compute         pp grains property/local patom1 patom2 cutoff radius");
    d.line("variable        fres atom sqrt(f_fc[1]^2+f_fc[2]^2+f_fc[3]^2)");
    d.line("compute         fres grains reduce ave v_fres");
    d.line("compute         fcon grains reduce ave c_pl[2]");
    d.var("ub", "(c_fcon>0)*c_fres/(c_fcon+(c_fcon==0))+(c_fcon==0)", "unbalanced ratio");
    d.comment("largest component of sum F (x) x / V over p: the static closure residual");
    {
      std::string list;
      const char* ax[3] = {"x", "y", "z"};
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          const std::string name = std::string("m") + ax[a] + ax[b];
          d.line("variable        " + name + " atom f_fc[" + std::to_string(a + 1) + "]*" + ax[b]);
          list += " v_" + name;
        }
      d.line("compute         mom grains reduce sum" + list);
    }
    d.var("rres", "(max(c_mom)*(max(c_mom)>=-min(c_mom))-min(c_mom)*(max(c_mom)<-min(c_mom)))/(PI*v_Rlat^2*v_H*v_p)");
    d.line("compute         cn grains contact/atom");
    d.line("compute         Z grains reduce ave c_cn");
    d.comment("boundary record, one row per servo atom and frame (out/boundary.lammpstrj)");
    d.line("variable        b_stage atom v_stage");
    d.line("variable        b_p atom v_pnow");
    d.line("variable        b_fbx atom -c_sum_b[1]");
    d.line("variable        b_fby atom -c_sum_b[2]");
    d.line("variable        b_fbz atom -c_sum_b[3]");
    d.line("variable        b_ftx atom -c_sum_t[1]");
    d.line("variable        b_fty atom -c_sum_t[2]");
    d.line("variable        b_ftz atom v_Ft");
    d.line("variable        b_fr atom v_Fr");
    d.line("variable        anyc atom f_wb[1]+f_wt[1]+f_wc[1]");
  }

  void membrane_pressure() {
    const MembraneExport& m = *st.membrane;
    d.section("bonded membrane (Eq. 1 normal bonds; read in at the consolidated radius, or with the grains)");
    d.comment("pressure p A0 (H/H_ref) along the horizontal outward normal at each free sphere, A0 = its");
    d.comment("tributary area and rho0 = its axis distance at creation (d_pa = A0/rho0): the area follows");
    d.comment("the hoop and axial stretch of the lattice; the normal's axial tilt is left out");
    d.var("Href", num(m.top_z - m.bottom_z), "[m] height of the lattice in membrane.data");
    d.line("variable        pfx atom -v_pnow*d_pa*v_H/v_Href*x");
    d.line("variable        pfy atom -v_pnow*d_pa*v_H/v_Href*y");
    d.line("variable        mfx atom -v_alpha_m*abs(fx)*((vx>0)-(vx<0))");
    d.line("variable        mfy atom -v_alpha_m*abs(fy)*((vy>0)-(vy<0))");
    d.line("variable        mfz atom -v_alpha_m*abs(fz)*((vz>0)-(vz<0))");
  }

  void dumps(const std::string& every, bool append, bool membrane_on) {
    const std::string atoms_cols = "id type x y z vx vy vz omegax omegay omegaz radius mass f_fc[1] f_fc[2] f_fc[3]";
    std::string wall_cols = "id radius";
    for (const char* w : {"wb", "wt", "wc"})
      for (int k = 1; k <= 7; ++k) wall_cols += " f_" + std::string(w) + "[" + std::to_string(k) + "]";
    const std::string boundary_cols =
        "id x y z vx vy vz v_b_stage v_b_p v_b_fbx v_b_fby v_b_fbz v_b_ftx v_b_fty v_b_ftz v_b_fr";
    const std::string app = append ? " append yes" : "";
    d.line("dump            da grains custom " + every + " out/atoms.lammpstrj " + atoms_cols);
    d.line("dump_modify     da sort id format float %.15g" + app);
    d.line("dump            dp grains local " + every + " out/pairs.local c_pp[1] c_pp[2] c_pl[*]");
    d.line("dump_modify     dp format float %.15g" + app);
    d.line("dump            dw grains custom " + every + " out/walls.lammpstrj " + wall_cols);
    d.line("dump_modify     dw sort id thresh v_anyc > 0.5 format float %.15g" + app);
    d.line("dump            db servo custom " + every + " out/boundary.lammpstrj " + boundary_cols);
    d.line("dump_modify     db sort id format float %.15g" + app);
    if (membrane_on) {
      d.line("dump            dm mem custom " + every +
             " out/membrane.lammpstrj id type x y z vx vy vz radius mass f_fcm[1] f_fcm[2] f_fcm[3] v_pfx v_pfy");
      d.line("dump_modify     dm sort id format float %.15g" + app);
      d.line("dump            dmb mem local " + every + " out/bonds.local c_bp[1] c_bp[2] c_bl[*]");
      d.line("dump_modify     dmb format float %.15g" + app);
      d.line("dump            dmp all local " + every + " out/mempairs.local c_ppm[*] c_plm[*]");
      d.line("dump_modify     dmp format float %.15g" + app);
    }
  }

  void undumps(bool membrane_on) {
    for (const char* n : {"da", "dp", "dw", "db"}) d.line(std::string("undump          ") + n);
    if (membrane_on)
      for (const char* n : {"dm", "dmb", "dmp"}) d.line(std::string("undump          ") + n);
  }

  void output_setup() {
    d.section("output: every dump writes on the same steps (frames)");
    if (bonded) {
      d.line("compute         bl mem bond/local dist force fx fy fz");
      d.line("compute         bp mem property/local batom1 batom2");
      d.comment("all contacts with their atom types (the reader takes those with a membrane sphere)");
      d.line("compute         plm all pair/local dist force fx fy fz p10 p11 p12 cutoff radius");
      d.line("compute         ppm all property/local patom1 patom2 ptype1 ptype2 cutoff radius");
    }
    d.line("thermo_style    custom step v_stage v_eps v_pnow v_pw v_stop v_smean v_Rlat v_H v_ub v_rres c_Z ke cpu");
    d.line("thermo_modify   norm no lost error");
    d.line("thermo          ${every_steps}");
  }

  void generation_stage() {
    d.section("stage 1: generation -- growth in the fixed container, frictionless, alpha >= 0.3");
    d.var("alpha", num(alpha_gen));
    d.var("pnow", "0");
    dumps("${every_steps}", false, false);
    // by step, not ramp(): ramp() cannot be evaluated between runs (the size reached is read after)
    d.var("g0", "$(step)");
    d.var("gs", "v_f0+(1-v_f0)*(step-v_g0)/v_growth_steps", "size factor, f0 -> 1 over the run");
    d.line("fix             grow grains adapt 1 atom diameter v_gs scale yes mass no reset no");
    d.comment("jammed before e0 (Z >= 4 and the packing carries more than p): stop growing here");
    d.var("jam", "(step>0)*(c_Z>=4)*(v_smean>v_p)");
    d.line("fix             halt_g all halt ${check} v_jam > 0.5 error continue");
    d.line("run             ${growth_steps}");
    d.var("gs_end", "$(v_gs)");
    d.line("unfix           halt_g");
    d.line("unfix           grow");
    d.comment("masses follow the sizes reached (the same as before unless jammed); a smaller timestep if jammed");
    d.line("set             group grains density ${rho}");
    d.var("dt", "$(v_dt*v_gs_end)", "the Rayleigh time shrinks with the sizes reached");
    d.line("timestep        ${dt}");
    d.line("if \"${gs_end} < 1\" then \"print 'warning: generation jammed at size factor ${gs_end} before e0'\"");
    d.comment("relaxation until the unbalanced ratio is below tol_eq");
    walls(container_args, alpha_gen, false, false);
    d.line("fix             halt_r all halt ${check} v_ub < ${tol_eq} error continue");
    d.line("run             ${max_cons}");
    d.line("unfix           halt_r");
    d.line("pair_coeff      * * " + pair_args);
    d.var("alpha", num(alpha));
  }

  void consolidation_stage() {
    // --- stage 2: consolidation
    d.section("stage 2: consolidation -- p ramped on the lateral wall and the top platen, bottom fixed");
    d.var("stage", "2");
    if (!bonded) d.var("kn_c", num(kn_cyl));
    walls(cons_args, alpha, false, mem_start);
    if (!generate) dumps("${every_steps}", false, mem_start);
    d.comment("the ramp starts at the stress the packing carries (capped at p): measured by a run 0");
    d.line("run             0");
    d.var("p0", "$(v_smean*(v_smean>0)*(v_smean<v_p)+v_p*(v_smean>=v_p))");
    d.var("pnow", "v_p-(v_p-v_p0)*(1-elapsed*dt/v_ramp_time)*(elapsed*dt<v_ramp_time)");
    d.line("variable        vcyl atom f_sv[1]");
    d.line("variable        vtop atom f_sv[2]");
    d.var("vbot", "0");
    if (mem_start) d.line("variable        vcyl atom 0");
    walls(cons_args, alpha, false, mem_start);
    d.comment("consolidated: wall pressure and top stress within tol_p of p, unbalanced ratio below tol_eq" +
              std::string(servo_container ? "" : ", resultant residual below tol_res"));
    d.var("ep", mem_start ? "0" : "abs(v_pw-v_p)/v_p");
    d.var("et", "abs(v_stop-v_p)/v_p");
    d.var("cons_done", "(elapsed*dt>=v_ramp_time)*(v_ep<v_tol_p)*(v_et<v_tol_p)*(v_ub<v_tol_eq)" +
                           std::string(servo_container ? "" : "*(v_rres<v_tol_res)"));
    d.line("fix             halt_c all halt ${check} v_cons_done > 0.5 error continue");
    d.var("s0", "$(step)");
    d.line("run             ${max_cons}");
    d.line("unfix           halt_c");
    d.line(
        "if \"$(step-v_s0) >= ${max_cons}\" then \"print 'error: consolidation: no equilibrium at p within "
        "loading.max_consolidation_steps (unbalanced ratio $(v_ub), resultant $(v_rres))'\" \"quit 1\"");
  }

  void membrane_put_on() {
    const MembraneExport& m = *st.membrane;
    d.section("membrane put on at the consolidated radius and platens, then a second consolidation");
    d.comment("membrane.data holds the lattice built for R = " + num(L.membrane_ref_radius) + " m between z = " +
              num(L.membrane_ref_bottom) + " and " + num(L.membrane_ref_top) + " m: it is scaled radially");
    d.comment("and axially onto the consolidated sample, and each bond type's rest length with it");
    d.var("fr", "$((v_R+" + num(m.radius[0]) + ")/(" + num(L.membrane_ref_radius) + "+" + num(m.radius[0]) + "))");
    d.var("fz", "$(v_H/" + num(L.membrane_ref_top - L.membrane_ref_bottom) + ")");
    d.var("zb_put", "$(v_zb)");
    d.line("read_data       membrane.data add append group mem fix pa NULL PressureAreas");
    d.line(mem_fill);
    d.line("variable        mdx atom x*(v_fr-1)");
    d.line("variable        mdy atom y*(v_fr-1)");
    d.line("variable        mdz atom v_zb_put+(z-" + num(L.membrane_ref_bottom) + ")*v_fz-z");
    d.line("displace_atoms  mem move v_mdx v_mdy v_mdz units box");
    for (std::size_t t = 0; t < L.bond_type_h.size(); ++t)
      d.line("bond_coeff      " + std::to_string(t + 1) + " " + num(0.5 * m.normal_stiffness) + " $(sqrt((" +
             num(L.bond_type_h[t]) + "*v_fr)^2+(" + num(L.bond_type_v[t]) + "*v_fz)^2))");
    d.comment("the rigid wall leaves (its servo atom parked near the box edge)");
    d.line("variable        vcyl atom 0");
    d.line("set             atom " + id_c + " x " + num(0.95 * L.box[1]));
    d.var("pnow", "v_p");
    walls(container_args, alpha, false, true);
    undumps(false);
    dumps("${every_steps}", true, true);
    d.var("ep", "0");
    d.var("cons_done", "(v_et<v_tol_p)*(v_ub<v_tol_eq)*(v_rres<v_tol_res)");
    d.line("fix             halt_m all halt ${check} v_cons_done > 0.5 error continue");
    d.var("s0", "$(step)");
    d.line("run             ${max_cons}");
    d.line("unfix           halt_m");
    d.line(
        "if \"$(step-v_s0) >= ${max_cons}\" then \"print 'error: consolidation with the membrane: no equilibrium "
        "within loading.max_consolidation_steps'\" \"quit 1\"");
  }

  void shear_stage() {
    // --- stage 3: shear
    d.section("stage 3: shear -- bottom platen up at vshear, top fixed, lateral servo at p");
    d.var("H0", "$(v_H)", "[m] height at the start of the shear");
    d.var("nframe", "$(round((v_every_strain>0)*v_every_strain*v_H0/(v_vshear*dt)+(v_every_strain==0)*v_every_steps))",
          "steps between shear frames");
    d.var("nshear", "$(round(v_target*v_H0/(v_vshear*dt*v_nframe)+0.5*(v_target*v_H0<v_vshear*dt*v_nframe))*v_nframe)",
          "whole frames: eps_a ends at the target to the rounding of one frame's steps");
    d.comment("the last consolidation steps continue (servo at p) until the shear starts on a frame step");
    undumps(bonded);
    d.var("pnow", "v_p");
    walls(bonded ? container_args : cons_args, alpha, false, bonded);
    d.line("run             $((v_nframe-step%v_nframe)%v_nframe)");
    d.var("stage", "3");
    d.var("H0", "$(v_H)");
    d.var("eps", "1-v_H/v_H0");
    d.line("variable        vtop atom 0");
    d.var("vbot", "${vshear}");
    if (bonded) d.line("variable        vcyl atom 0");
    walls(bonded ? container_args : cons_args, alpha, false, bonded);
    dumps("${nframe}", true, bonded);
    d.line("thermo          ${nframe}");
    d.line("run             ${nshear}");
    d.line("print           \"TRIAXKIT_DONE step $(step) eps_a $(v_eps:%.6f) q $(v_stop-v_pw:%.6g) Pa\"");
  }

  void final_notes() {
    if (bonded)
      notes.push_back(
          "bonded membrane: normal bonds of Eq. 1 as harmonic bonds (exact at nu = 1/3); the shear springs "
          "k_s are left out (nu = " +
          num(s.membrane.poisson_ratio) + ": k_s = " + num(st.membrane->shear_stiffness) +
          " N/m; the lattice then has nu = 1/3 and E' = 2E/(3(1-nu)) instead of E, nu); the pressure acts "
          "along the horizontal outward normal on an area that follows the hoop and axial stretch");
    notes.push_back(
        "Cundall local damping on forces only (LAMMPS 29Sep2021 has no per-atom torque fix), with the "
        "sign of the half-step velocity in both half kicks, applied as a kick of N alpha |F| every N = " +
        std::to_string(damping_kick_steps(st)) +
        " steps (one critical timestep; at most N alpha < 1): the same impulse while F and v keep their "
        "signs over N steps (`lmp -var damp_every 1` damps every step)");
    notes.push_back("servo velocities updated every " + std::to_string(servo_update_steps(s)) +
                    " steps (1/gain of the faster servo), with the correction of as many per-step updates "
                    "(`lmp -var servo_every 1` updates every step)");
  }
};

}  // namespace

std::string lammps_deck(const sim::Scene& s, const ExportState& st, const DeckLayout& L,
                        std::vector<std::string>& notes) {
  return DeckWriter(s, st, L, notes).write();
}

}  // namespace tx::exporters
