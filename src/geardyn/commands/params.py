"""``geardyn params``: the nondimensional groups of a case (and its physical scales)."""

from __future__ import annotations

import math

from ..io import dumps


def register(sub) -> None:
    p = sub.add_parser("params", help="print the nondimensional groups of a case",
                       description="Print the nondimensional groups (the paper's symbols, "
                       "derived ones included), the natural modes in contact (w/wn and the two "
                       "largest displacement shares), and for a physical config omega_n "
                       "[rad/s], z1, the driving-gear speed [rpm] at which w_bar = 1 and the "
                       "critical speeds [rpm] at which the mesh frequency equals each natural "
                       "frequency.")
    p.add_argument("config", help="config file (.toml) or preset name")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def params_report(model) -> dict:
    """The dictionary printed by ``geardyn params --json``."""
    from ..numerics.linear import natural_modes
    if model.is_train:
        return train_report(model)
    nd = model.nondim
    out = {"case": model.name, "source": model.source,
           "nondimensional": nd.as_dict(derived=True),
           "states": list(model.system.state_names)}
    # the report's keys as before (the mode shapes are not part of it)
    modes = [{k: v for k, v in m.items() if k != "shape"} for m in natural_modes(nd)]
    freqs = [m["w_over_wn"] for m in modes]
    if model.physical is not None:  # the driving-gear speed whose mesh frequency is w_i
        for m in modes:
            m["critical_speed_rpm"] = model.physical.speed_rpm(m["w_over_wn"])
    out["natural_frequencies"] = modes
    if model.physical is not None:
        ph = model.physical
        out["physical"] = {k: {"value": v, "unit": ph.UNITS.get(k, "-")}
                           for k, v in ph.as_dict().items()}
        out["omega_n"] = ph.omega_n
        out["omega_n_unit"] = "rad/s"
        out["z1"] = ph.z1
        out["m"] = {"value": ph.m, "unit": "kg"}
        out["Fm_N"] = {"value": ph.Fm, "unit": "N"}
        out["speed_rpm_at_omega_1"] = ph.speed_rpm(1.0)
        out["natural_frequencies_rpm"] = [ph.speed_rpm(float(f)) for f in freqs]
        out["critical_speeds_rpm"] = [m["critical_speed_rpm"] for m in modes]
    if model.extra:
        out["geometry"] = model.extra
    iso = iso_dynamic_factor_block(model)
    if iso is not None:
        out["iso6336_dynamic_factor"] = iso
    return out


def train_report(model) -> dict:
    """``params --json`` of a train: its bodies, meshes and shafts with their units, the speed
    ratios, the mesh-frequency ratios and the common period T, the static mesh forces and shaft
    torques, and the natural modes with the input speeds at which each mesh's frequency meets
    them."""
    from ..model.train import torque_order
    from ..numerics.linear import natural_modes
    tr = model.train
    s = model.system
    ratios = tr.speed_ratios()
    mesh_r = tr.mesh_frequency_ratios()
    per = tr.periods()
    static = tr.static_torques()
    out = {"case": model.name, "source": model.source, "kind": "train",
           "input": tr.input, "output": tr.output,
           "input_torque": {"value": tr.input_torque, "unit": "N m"},
           "omega_n": s.omega_n, "omega_n_unit": "rad/s",
           "omega_n_note": f"wn = sqrt(km/m) of the reference mesh '{s.meshes[0].name}'",
           "speed_ratios": {k: {"value": float(v), "exact": str(v)} for k, v in ratios.items()},
           "states": list(s.state_names), "meshes": [], "shafts": []}
    for i, (m, law) in enumerate(zip(tr.meshes, s.meshes)):
        out["meshes"].append({
            "name": m.name, "driving": m.driving, "driven": m.driven,
            "km": {"value": law.km, "unit": "N/m"}, "b": {"value": law.b, "unit": "m"},
            "mesh_frequency_per_input_rev": {"value": float(mesh_r[i]), "exact": str(mesh_r[i])},
            "cycles_per_T": per["mesh"][i],
            "static_force": {"value": static[m.name], "unit": "N"}})
    for sh in s.shafts:
        out["shafts"].append({"name": sh.name,
                              "static_torque": {"value": static[sh.name], "unit": "N m"}})
    out["period_T"] = {"input_revolutions": float(per["input_revolutions"]),
                       "exact": str(per["input_revolutions"]),
                       "mesh_cycles": dict(zip((m.name for m in tr.meshes), per["mesh"])),
                       "torque_order_cycles": per["torque"],
                       "torque_orders": [str(torque_order(h[0])) for h in tr.torque_harmonics]}
    modes = [{k: v for k, v in m.items() if k != "shape"} for m in natural_modes(s)]
    for md in modes:  # the input speed at which each mesh's tooth frequency is the mode's
        md["critical_input_speed_rpm"] = {
            m.name: md["w_over_wn"] * s.omega_n * 60.0 / (2 * math.pi * float(mesh_r[i]))
            for i, m in enumerate(tr.meshes)}
    out["natural_frequencies"] = modes
    return out


def _print_train(rep) -> None:
    print(f"case {rep['case']} ({rep['source']}): a train, input {rep['input']}, output "
          f"{rep['output']}, input torque {rep['input_torque']['value']:.6g} N m")
    print(f"omega_n = {rep['omega_n']:.6g} rad/s ({rep['omega_n_note']})")
    print("speed ratios (over the input): " + ", ".join(
        f"{k} {v['exact']}" for k, v in rep["speed_ratios"].items()))
    print("meshes:")
    for m in rep["meshes"]:
        print(f"  {m['name']}: {m['driving']} -> {m['driven']}, km {m['km']['value']:.4g} N/m, "
              f"b {m['b']['value'] * 1e6:.4g} um, {m['mesh_frequency_per_input_rev']['exact']} "
              f"mesh cycles per input revolution, static force "
              f"{m['static_force']['value']:.6g} N")
    for sh in rep["shafts"]:
        print(f"  shaft {sh['name']}: static torque {sh['static_torque']['value']:.6g} N m")
    T = rep["period_T"]
    print(f"common period T = {T['exact']} input revolution{'' if T['exact'] == '1' else 's'} ("
          + ", ".join(f"{k} {v}" for k, v in T["mesh_cycles"].items()) + " mesh cycles)"
          + "".join(f", torque order {o}: {c} cycle{'' if c == 1 else 's'}"
                    for o, c in zip(T["torque_orders"], T["torque_order_cycles"])))
    _print_states(rep)
    print("natural modes in contact at mean stiffness (undamped, no friction):")
    for md in rep["natural_frequencies"]:
        crit = ", ".join(f"{k} {v:.1f}" for k, v in md["critical_input_speed_rpm"].items())
        print(f"  {md['mode']:3d}  w/wn {md['w_over_wn']:.4f}  {md['label']}  critical input "
              f"speed [rpm]: {crit}")


def _print_states(rep) -> None:
    """The state vector's names in order: what --initial and --guess take, one value each."""
    print(f"states ({len(rep['states'])}, the values of --initial and --guess in this order): "
          + ", ".join(rep["states"]))


def iso_dynamic_factor_block(model) -> dict | None:
    """The ISO 6336-1 method B dynamic factor of a ``[geometry]`` case (n_E1 [rpm] of the
    driving gear, every factor, and N, the range and K_v at the config's ``[simulation]`` speed
    or omega when it has one); None for a case without ``[geometry]``."""
    if "geometry" not in model.config:
        return None
    from ..model.geometry import iso_dynamic_factor_of_case
    from ..model.operating_point import at
    kv = iso_dynamic_factor_of_case(model)
    sim = model.config.get("simulation", {})
    speed = None
    if "speed" in sim or "omega" in sim:
        speed = at(model).speed_rpm
    return kv.as_dict(speed_rpm=speed)


def run(args) -> int:
    from .. import load
    from ..numerics.linear import MODE_SHARE_SHOWN
    model = load(args.config)
    rep = params_report(model)
    if args.json:
        print(dumps(rep), end="")
        return 0
    if model.is_train:
        _print_train(rep)
        return 0
    print(f"case {model.name} ({model.source})")
    print("nondimensional groups (Eq. 9):")
    for k, v in rep["nondimensional"].items():
        if isinstance(v, float):
            print(f"  {k:22s} {v:.6g}")
        else:
            print(f"  {k:22s} {v}")
    phys = model.physical is not None
    _print_states(rep)
    print("natural modes in contact at mean stiffness (undamped, no friction):")
    print("  mode    w/wn" + ("  critical n1 [rpm]" if phys else "")
          + "  largest displacement shares")
    for nf in rep["natural_frequencies"]:
        rpm = f"  {nf['critical_speed_rpm']:17.1f}" if phys else ""
        shares = f"{nf['dominant_dof']} {nf['dominant_share']:.2f}"
        if nf["second_share"] >= MODE_SHARE_SHOWN:
            shares += f", {nf['second_dof']} {nf['second_share']:.2f}"
        print(f"  {nf['mode']:4d}  {nf['w_over_wn']:.4f}{rpm}  {shares}")
    if phys:
        print("  (critical n1: the driving-gear speed at which the mesh frequency equals the "
              "natural frequency)")
    if model.physical is not None:
        print(f"omega_n = {rep['omega_n']:.6g} rad/s ({rep['omega_n'] / (2 * math.pi):.6g} Hz)")
        print(f"z1 = {rep['z1']}")
        print(f"equivalent mass m = {rep['m']['value']:.6g} kg, mean load Fm = "
              f"{rep['Fm_N']['value']:.6g} N")
        print(f"w_bar = 1 at n1 = {rep['speed_rpm_at_omega_1']:.6g} rpm (driving gear)")
    helical = (model.extra or {}).get("helical")
    if helical:
        print(helical["note"])
    iso = rep.get("iso6336_dynamic_factor")
    if iso is not None:
        line = (f"ISO 6336-1 method B: n_E1 = {iso['resonance_speed_n_E1_rpm']:.6g} rpm "
                f"(driving gear), N_S = {iso['N_S']:.4g}")
        if "missing" in iso:
            line += "; K_v needs 'accuracy_grade' or 'pitch_deviation' and 'profile_deviation'"
        else:
            line += (f", K_v {iso['K_v_main_resonance']:.4g} in the main resonance, "
                     f"{iso['K_v_supercritical']:.4g} supercritical")
            at_ref = iso.get("at_reference_speed")
            if at_ref:
                line += (f"; at {at_ref['speed_rpm']:.6g} rpm: N = {at_ref['N']:.4g} "
                         f"({at_ref['range']}), K_v = {at_ref['K_v']:.4g}")
        print(line)
    return 0
