"""Command-line commands owned by ``ground_sim`` (registered into ``pinpoint``).

``pinpoint gravity accel``  body-fixed GRGM1200A acceleration at a point (eqs. 3.23-3.26)
``pinpoint gravity map``    radial gravity anomaly map (Fig. 6.6 style, Mollweide)
``pinpoint bench truth``    truth-model speed: us per gravity evaluation vs degree and the
                            time to propagate a flight (issue 4 benchmarks)
``pinpoint fly``            software-in-the-loop landing (issue 6; :mod:`ground_sim.sil.cli`)
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time

import numpy as np

from flightsw.cli import command_group
from flightsw.errors import ConfigError


def _finite(text: str, key: str, lo: float, hi: float, unit: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ConfigError(
            f"not a number: {text!r}; allowed [{lo:g}, {hi:g}] {unit}", key=key
        ) from None
    if not (math.isfinite(v) and lo <= v <= hi):
        raise ConfigError(f"{text!r} is out of range; allowed [{lo:g}, {hi:g}] {unit}", key=key)
    return v


def _degree(text: str, key: str = "--degree") -> int:
    from ground_sim.environment.gravity_field import GRGM1200A_MAX_DEGREE

    try:
        n = int(text)
    except ValueError:
        raise ConfigError(
            f"not an integer: {text!r}; allowed [0, {GRGM1200A_MAX_DEGREE}]", key=key
        ) from None
    if not 0 <= n <= GRGM1200A_MAX_DEGREE:
        raise ConfigError(f"{n} is out of range; allowed [0, {GRGM1200A_MAX_DEGREE}]", key=key)
    return n


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``gravity accel``, ``gravity map`` and ``bench truth`` to the ``pinpoint`` parser."""
    g = sub.add_parser("gravity", help="lunar gravity model (GRAIL GRGM1200A, eqs. 3.23-3.26)")
    gsub = g.add_subparsers(dest="gravity_command", metavar="ACTION")
    gsub.required = True

    a = gsub.add_parser("accel", help="body-fixed acceleration at latitude/longitude/altitude")
    a.add_argument("--lat", required=True, help="latitude [deg], -90..90")
    a.add_argument("--lon", required=True, help="longitude [deg], -360..360 (east positive)")
    a.add_argument("--alt", required=True, help="altitude above the surface sphere [m]")
    a.add_argument("--degree", default="100", help="degree and order, 0..1200 (default 100)")
    a.add_argument("--scenario", default=None, help="scenario TOML for GM and radii")
    a.add_argument("--json", action="store_true", help="print one JSON object")
    a.set_defaults(func=cmd_gravity_accel)

    m = gsub.add_parser("map", help="radial gravity anomaly map, Fig. 6.6 style (PNG)")
    m.add_argument("--degree", default="140", help="degree and order, 0..1200 (default 140)")
    m.add_argument("--alt", default="0", help="altitude above the surface sphere [m]")
    m.add_argument("--out", required=True, help="output PNG file")
    m.add_argument("--resolution", default="1.0", help="grid spacing [deg], 0.1..10 (default 1)")
    m.add_argument("--scenario", default=None, help="scenario TOML for GM and radii")
    m.set_defaults(func=cmd_gravity_map)

    bsub = command_group(sub, "bench", "timing and memory benchmarks")
    t = bsub.add_parser("truth", help="truth-model speed: gravity us/eval, seconds per flight")
    t.add_argument("--scenario", default=None, help="scenario TOML (default: reference)")
    t.add_argument("--duration", default="712", help="flight seconds to propagate (default 712)")
    t.add_argument("--degree", default=None, help="gravity degree (default: scenario's)")
    t.add_argument(
        "--degrees",
        default="2,10,50,100,140,200,400,660",
        help="comma-separated degrees for the us/eval table",
    )
    t.add_argument(
        "--stride",
        default="1",
        help="RK4 steps per call: 1 = step() every tick (the SIL worst case), N = advance(N)",
    )
    t.add_argument(
        "--breakdown",
        action="store_true",
        help="also time the compiled loop alone (one propagate call for the whole flight)",
    )
    t.add_argument(
        "--profile", action="store_true", help="also print a cProfile of the flight (slower)"
    )
    t.add_argument("--json", action="store_true", help="print one JSON object")
    t.set_defaults(func=cmd_bench_truth)

    from ground_sim.sil.cli import add_fly_parser

    add_fly_parser(sub)


def _point(args: argparse.Namespace):
    from flightsw.attitude import cartesian_from_spherical
    from flightsw.mission.scenario import load_scenario

    sc = load_scenario(args.scenario)
    lat = _finite(args.lat, "--lat", -90.0, 90.0, "deg")
    lon = _finite(args.lon, "--lon", -360.0, 360.0, "deg")
    alt = _finite(args.alt, "--alt", -2.0e4, 1.0e8, "m")
    radius = sc.moon.surface_radius_m + alt
    r_C = cartesian_from_spherical(radius, math.radians(lat), math.radians(lon))
    return sc, lat, lon, alt, radius, r_C


def cmd_gravity_accel(args: argparse.Namespace) -> int:
    from ground_sim.environment import SphericalHarmonicGravity, load_gravity_field

    degree = _degree(args.degree)
    sc, lat, lon, alt, radius, r_C = _point(args)
    field = load_gravity_field(degree)
    grav = SphericalHarmonicGravity(field, degree, gm_m3_s2=sc.moon.gm_m3_s2)
    a = grav.accel_C(r_C)
    V = grav.potential(r_C)
    la, lo = math.radians(lat), math.radians(lon)
    up = np.array([math.cos(la) * math.cos(lo), math.cos(la) * math.sin(lo), math.sin(la)])
    east = np.array([-math.sin(lo), math.cos(lo), 0.0])
    north = np.cross(up, east)
    g_pm = grav.gm_m3_s2 / radius**2
    out = {
        "model": field.name,
        "source": field.source,
        "degree": degree,
        "order": degree,
        "gm_m3_s2": grav.gm_m3_s2,
        "reference_radius_m": grav.radius_m,
        "frame": "body-fixed C (GRGM1200A: DE430 principal axes), x to the prime meridian",
        "lat_deg": lat,
        "lon_deg": lon,
        "alt_m": alt,
        "radius_m": radius,
        "r_body_m": r_C.tolist(),
        "a_body_m_s2": a.tolist(),
        "a_radial_m_s2": float(a @ up),
        "a_north_m_s2": float(a @ north),
        "a_east_m_s2": float(a @ east),
        "a_norm_m_s2": float(np.linalg.norm(a)),
        "point_mass_m_s2": g_pm,
        "radial_anomaly_mgal": float((-(a @ up) - g_pm) * 1e5),
        "potential_m2_s2": V,
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(
        f"{field.name} degree/order {degree}, GM {grav.gm_m3_s2:.10e} m^3/s^2, "
        f"R {grav.radius_m:.1f} m"
    )
    print(f"point: lat {lat:g} deg, lon {lon:g} deg, alt {alt:g} m (r = {radius:.3f} m)")
    print(
        f"a_body = [{a[0]:+.9e}, {a[1]:+.9e}, {a[2]:+.9e}] m/s^2 (|a| = {out['a_norm_m_s2']:.9f})"
    )
    print(
        f"radial {out['a_radial_m_s2']:+.9e}  north {out['a_north_m_s2']:+.9e}  "
        f"east {out['a_east_m_s2']:+.9e} m/s^2"
    )
    print(f"radial anomaly vs point mass: {out['radial_anomaly_mgal']:+.3f} mGal")
    return 0


def cmd_gravity_map(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from pathlib import Path

    import matplotlib.pyplot as plt
    from tqdm import tqdm

    from flightsw.mission.scenario import load_scenario
    from ground_sim.environment import SphericalHarmonicGravity, load_gravity_field
    from ground_sim.report.atomic import save_figure_atomic

    degree = _degree(args.degree)
    alt = _finite(args.alt, "--alt", -2.0e4, 1.0e7, "m")
    res = _finite(args.resolution, "--resolution", 0.1, 10.0, "deg")
    out_path = Path(args.out)
    parent = out_path.parent
    if parent.exists() and not parent.is_dir():
        raise ConfigError(f"{str(parent)!r} is a file, not a directory", key="--out")
    if out_path.is_dir():
        raise ConfigError("is a directory; give a file name such as map.png", key="--out")
    sc = load_scenario(args.scenario)
    field = load_gravity_field(degree)
    grav = SphericalHarmonicGravity(field, degree, gm_m3_s2=sc.moon.gm_m3_s2)
    radius = sc.moon.surface_radius_m + alt
    lats = np.arange(-90.0 + 0.5 * res, 90.0, res)
    lons = np.arange(-180.0 + 0.5 * res, 180.0, res)
    anomaly = np.empty((lats.size, lons.size))
    a = np.zeros(3)
    r = np.zeros(3)
    g_pm = grav.gm_m3_s2 / radius**2
    t0 = time.perf_counter()
    rows = tqdm(
        enumerate(np.radians(lats)), total=lats.size, desc="gravity map", unit="lat", leave=False
    )
    for i, lat in rows:
        cl, sl = math.cos(lat), math.sin(lat)
        for j, lon in enumerate(np.radians(lons)):
            r[0] = radius * cl * math.cos(lon)
            r[1] = radius * cl * math.sin(lon)
            r[2] = radius * sl
            grav.accel_C(r, out=a)
            anomaly[i, j] = (-(a @ r) / radius - g_pm) * 1e5  # mGal, + = extra pull
    elapsed = time.perf_counter() - t0
    lim = float(np.percentile(np.abs(anomaly), 99.0))
    fig = plt.figure(figsize=(10, 5.4))
    ax = fig.add_subplot(111, projection="mollweide")
    lon_e = np.radians(np.append(lons - 0.5 * res, lons[-1] + 0.5 * res))
    lat_e = np.radians(np.append(lats - 0.5 * res, lats[-1] + 0.5 * res))
    mesh = ax.pcolormesh(
        lon_e, lat_e, anomaly, cmap="RdBu_r", vmin=-lim, vmax=lim, shading="flat", rasterized=True
    )
    ax.grid(True, alpha=0.3)
    ax.set_title(
        f"{field.name} radial gravity anomaly, degree/order {degree}, altitude {alt:g} m\n"
        "red: stronger pull than the point mass, blue: weaker (cf. thesis Fig. 6.6)",
        fontsize=10,
    )
    cb = fig.colorbar(mesh, ax=ax, orientation="horizontal", fraction=0.05, pad=0.06)
    cb.set_label("radial anomaly [mGal]")
    save_figure_atomic(fig, out_path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    print(
        f"wrote {args.out}: {lats.size} x {lons.size} points in {elapsed:.2f} s, "
        f"anomaly {anomaly.min():+.0f} .. {anomaly.max():+.0f} mGal"
    )
    return 0


def gravity_us_per_eval(degrees: list[int], repeats: int = 5) -> dict[int, float]:
    """Best-of-``repeats`` microseconds per compiled gravity evaluation at each degree."""
    from ground_sim.environment import SphericalHarmonicGravity, load_gravity_field

    field = load_gravity_field(max(degrees))
    rng = np.random.default_rng(0)
    pts = rng.standard_normal((64, 3))
    pts *= (1.75e6 / np.linalg.norm(pts, axis=1))[:, None]
    result = {}
    a = np.zeros(3)
    for n in degrees:
        g = SphericalHarmonicGravity(field, n)
        g.accel_C(pts[0], out=a)
        calls = max(64, int(2.0e5 / (n * n + 50)))
        best = math.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            for i in range(calls):
                g.accel_C(pts[i % 64], out=a)
            best = min(best, (time.perf_counter() - t0) / calls)
        result[n] = best * 1e6
    return result


def cmd_bench_truth(args: argparse.Namespace) -> int:
    from flightsw.mission.scenario import load_scenario
    from ground_sim.actuators import ActuatorInput
    from ground_sim.truth_model import TruthModel

    sc = load_scenario(args.scenario)
    if args.degree is not None:
        n = _degree(args.degree)
        sc = dataclasses.replace(
            sc, truth=dataclasses.replace(sc.truth, gravity_degree=n, gravity_degree_ap=None)
        )
    duration = _finite(args.duration, "--duration", 0.0, 1.0e4, "s")
    try:
        degrees = [_degree(d.strip(), "--degrees") for d in args.degrees.split(",") if d.strip()]
    except ConfigError:
        raise
    us = gravity_us_per_eval(degrees) if degrees else {}
    t0 = time.perf_counter()
    truth = TruthModel(sc)
    build_s = time.perf_counter() - t0
    steps = round(duration * truth.tick_rate_hz / truth.step_ticks)
    cmd = ActuatorInput(
        thrust_N=0.8 * sc.vehicle.engine.thrust_max_N, torque_B_Nm=np.array([0.5, -0.3, 0.1])
    )
    truth.step(cmd)  # compile/warm up
    truth.reset()
    stride = int(_finite(args.stride, "--stride", 1, 1e6, "steps"))

    def fly() -> None:
        if stride == 1:
            for _ in range(steps):
                truth.step(cmd)
        else:
            done = 0
            while done < steps:
                n = min(stride, steps - done)
                truth.advance(cmd, n)
                done += n

    t0, c0 = time.perf_counter(), time.process_time()
    fly()
    run_s, cpu_s = time.perf_counter() - t0, time.process_time() - c0
    flown = steps * truth.step_ticks / truth.tick_rate_hz
    loop_us = None
    if args.breakdown:
        truth.reset()
        truth._set_command(cmd.thrust_N, cmd.torque_B_Nm)
        c0 = time.process_time()
        truth.integrator.propagate(steps, truth.mass_table)
        loop_us = 1e6 * (time.process_time() - c0) / max(steps, 1)
    profile_rows = []
    if args.profile:
        import cProfile
        import pstats

        truth.reset()
        prof = cProfile.Profile()
        prof.enable()
        fly()
        prof.disable()
        stats = pstats.Stats(prof)
        total = sum(v[2] for v in stats.stats.values())
        for (file, line, name), (_cc, ncalls, tt, _ct, _) in sorted(
            stats.stats.items(), key=lambda kv: -kv[1][2]
        )[:10]:
            where = f"{file.rsplit('/', 2)[-1] if '/' in file else file}:{line}({name})"
            profile_rows.append(
                {"function": where, "calls": ncalls, "self_s": tt, "share": tt / total}
            )
    out = {
        "gravity_us_per_eval": {str(k): v for k, v in us.items()},
        "flight_s": flown,
        "gravity_degree": sc.truth.gravity_degree,
        "gravity_degree_ap": sc.truth.gravity_degree_ap or sc.truth.gravity_degree,
        "third_bodies": list(sc.truth.third_bodies),
        "rotation": sc.truth.rotation,
        "tick_rate_hz": truth.tick_rate_hz,
        "rk4_step_s": truth.step_ticks / truth.tick_rate_hz,
        "steps": steps,
        "steps_per_call": stride,
        "build_s": build_s,
        "wall_s": run_s,
        "cpu_s": cpu_s,
        "us_per_step": 1e6 * run_s / max(steps, 1),
        "real_time_factor": flown / run_s if run_s > 0 else math.inf,
    }
    if loop_us is not None:
        out["compiled_loop_cpu_us_per_step"] = loop_us
        out["python_cpu_us_per_step"] = 1e6 * cpu_s / max(steps, 1) - loop_us
    if profile_rows:
        out["profile"] = profile_rows
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    if us:
        print("gravity evaluation (compiled kernel, best of 5):")
        for k, v in us.items():
            print(f"  degree {k:>4}: {v:10.2f} us")
    print(
        f"truth model: {flown:g} s of flight, degree {sc.truth.gravity_degree} "
        f"(AP {out['gravity_degree_ap']}), third bodies "
        f"{','.join(sc.truth.third_bodies) or 'none'}, rotation {sc.truth.rotation}, "
        f"RK4 step {1e3 * out['rk4_step_s']:.3f} ms ({steps} steps)"
    )
    print(
        f"  {run_s:.2f} s wall ({out['us_per_step']:.1f} us/step), "
        f"{out['real_time_factor']:.1f}x real time; {cpu_s:.2f} s CPU; build {build_s:.2f} s"
    )
    if loop_us is not None:
        print(
            f"  CPU per step: compiled loop {loop_us:.1f} us, Python around it "
            f"{out['python_cpu_us_per_step']:.1f} us"
        )
    if profile_rows:
        print("profile of the same flight (cProfile self time, top 10):")
        for row in profile_rows:
            print(
                f"  {100 * row['share']:5.1f} %  {row['self_s']:7.3f} s  {row['calls']:>8}  "
                f"{row['function']}"
            )
    return 0
