#!/usr/bin/env python3
"""The calibration sweep (`results/calibration.csv`, from `cargo run --release --example calibrate`)
as the Markdown table results/README.md quotes, best score first within each block, the check rows
at the other densities last:

    python3 scripts/calibration_table.py results/calibration.csv

With `--bounds`, Table 3's consistency with eq. 15 under each reading instead: the scale at which
TLACC costs what the paper's MPC costs, the least cost of an episode with the paper's PASAC and
MPC rows' speed and lane changes at that scale (`RewardConfig::cost_lower_bound`) beside their
published costs, and whether TLACC meets issue 11's gates there:

    python3 scripts/calibration_table.py --bounds results/calibration.csv
"""

import csv
import sys


def fmt_interval(v: str) -> str:
    return "-" if v == "" else f"{float(v):.1f}"


def main(path: str) -> None:
    with open(path, encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    print(
        "| gap cost | first input | hold (s) | terminal (s) | max jerk (m/s³) | leader filter (s) "
        "| start | density | collisions | speed (m/s) | lane changes | cost | jerk RMS mean / max "
        "| ep. jerk RMS > 1.5 | passed leader | max changes | min interval (s) | cap steps | score |"
    )
    print("|" + "---|" * 19)
    main_rows = [r for r in rows if float(r["density"]) == 0.11]
    checks = [r for r in rows if float(r["density"]) != 0.11]
    for r in main_rows + checks:
        print(
            f"| {r['gap_cost']} | {r['first_input']} | {float(r['min_change_interval_s']):g} "
            f"| {float(r['terminal_lookahead_s']):g} | {float(r['max_jerk']):g} "
            f"| {float(r['leader_speed_filter_s']):g} | {r['start']} | {float(r['density']):.2f} "
            f"| {r['collisions']} | {float(r['avg_speed']):.2f} | {r['lane_changes']} "
            f"| {float(r['reward']):.2f} "
            f"| {float(r['jerk_rms_mean']):.2f} / {float(r['jerk_rms_max']):.2f} | {r['rough_episodes']} "
            f"| {100 * float(r['pass_rate']):.0f}% | {r['max_lane_changes']} "
            f"| {fmt_interval(r['min_lane_change_interval_s'])} "
            f"| {100 * float(r['cap_intervention_rate']):.2f}% | {float(r['score']):.2f} |"
        )


def bounds(path: str) -> None:
    with open(path, encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    print(
        "| gap cost | first input | hold (s) | terminal (s) | max jerk (m/s³) | leader filter (s) "
        "| start | density | scale (/s) | PASAC bound | PASAC paper | MPC bound | MPC paper "
        "| paper rows reachable | TLACC gates |"
    )
    print("|" + "---|" * 15)
    main_rows = [r for r in rows if float(r["density"]) == 0.11]
    checks = [r for r in rows if float(r["density"]) != 0.11]
    for r in main_rows + checks:
        print(
            f"| {r['gap_cost']} | {r['first_input']} | {float(r['min_change_interval_s']):g} "
            f"| {float(r['terminal_lookahead_s']):g} | {float(r['max_jerk']):g} "
            f"| {float(r['leader_speed_filter_s']):g} | {r['start']} | {float(r['density']):.2f} "
            f"| {float(r['scale_to_paper_mpc']):.3f} | {float(r['bound_paper_pasac']):.2f} "
            f"| {float(r['paper_pasac_cost']):.2f} | {float(r['bound_paper_mpc']):.2f} "
            f"| {float(r['paper_mpc_cost']):.2f} | {r['paper_rows_reachable']} | {r['tlacc_gates']} |"
        )
    both = [r for r in rows if r["paper_rows_reachable"] == "true" and r["tlacc_gates"] == "true"]
    print(f"\nreadings with every paper row reachable and TLACC's gates met: {len(both)}")


if __name__ == "__main__":
    args = sys.argv[1:]
    if args and args[0] == "--bounds":
        bounds(args[1] if len(args) > 1 else "results/calibration.csv")
    else:
        main(args[0] if args else "results/calibration.csv")
