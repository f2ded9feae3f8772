"""Write the hostile-file corpus of tests/test_loaders.py (run from the repo root; files are committed).

Each file is a way a reviewer fooled, hung or crashed a loader. ``EXPECT`` below says
what hexlab must do with it: ``ok`` (read correctly) or the words of its one-line error.
Files too large to commit (a 200 kB CSV field, 200,000 nested brackets) and special
files (a FIFO, a symlink to /dev/zero) are made by the test itself.
"""

from __future__ import annotations

import json
from pathlib import Path

HERE = Path(__file__).parent
ROOT = HERE.parent.parent
TRIPOD = (ROOT / "data" / "gaits" / "tripod.csv").read_text()
ROBOT = (ROOT / "data" / "robots" / "ch3r.toml").read_text()


def tripod_rows() -> tuple[list[str], list[str]]:
    lines = TRIPOD.splitlines()
    head = [line for line in lines if line.startswith("#") or line.startswith("servo")]
    rows = [line for line in lines if line and not line.startswith("#") and not line.startswith("servo")]
    return head, rows


def states_json() -> list[list[int]]:
    _, rows = tripod_rows()
    return [[int(c) for c in r.split(",")[1:]] for r in rows]


def files() -> dict[str, bytes]:
    head, rows = tripod_rows()
    states = states_json()
    doc = {"format": "hexlab-gait", "version": 1, "name": "t", "states": states}
    out = {
        # gait CSV
        "gait_sorted_by_label.csv": "\n".join(head + sorted(rows)).encode(),
        "gait_columns_reordered.csv": ("servo,p9,p8,p7,p6,p5,p4,p3,p2,p1\n" + "\n".join(
            ",".join([r.split(",")[0], *reversed(r.split(",")[1:])]) for r in rows)).encode(),
        "gait_cr_only.csv": "\r".join(head + rows).encode(),
        "gait_crlf_bom.csv": b"\xef\xbb\xbf" + "\r\n".join(head + rows).encode(),
        "gait_unknown_label.csv": "\n".join(head + [rows[0].replace("FR_pelvis", "XX_pelvis"), *rows[1:]]).encode(),
        "gait_duplicate_label.csv": "\n".join(head + [rows[1], *rows[1:]]).encode(),
        "gait_some_labels.csv": "\n".join([rows[0], *[",".join(r.split(",")[1:]) for r in rows[1:]]]).encode(),
        "gait_bad_header.csv": "\n".join(["servo,a,b,c,d,e,f,g,h,i", *rows]).encode(),
        "gait_state_1e300.csv": "\n".join(head + [rows[0].rsplit(",", 1)[0] + ",1e300", *rows[1:]]).encode(),
        "gait_formula_name.csv": ("# hexlab gait x\n=cmd|' /C calc'!A0\n" + "\n".join(head[1:] + rows)).encode(),
        "gait_binary.csv": b"\x00\x01\x02" * 20,
        "gait_latin1.csv": "\n".join(head + rows).encode() + b"\n# caf\xe9",
        # gait JSON
        "gait_ok.json": json.dumps(doc).encode(),
        "gait_state_huge.json": json.dumps({**doc, "states": [[10 ** 30] * 9] + states[1:]}).encode(),
        "gait_duplicate_key.json": json.dumps(doc)[:-1].encode() + b', "name": "again"}',
        "gait_version_2.json": json.dumps({**doc, "version": 2}).encode(),
        "gait_servos_wrong.json": json.dumps({**doc, "servos": ["FR_pelvis"] * 18}).encode(),
        "gait_servos_reordered.json": json.dumps({**doc, "servos": [
            "FR_pelvis", "FR_hip", "FR_knee", "MR_pelvis", "MR_hip", "MR_knee", "RR_pelvis", "RR_hip", "RR_knee",
            "FL_pelvis", "FL_hip", "FL_knee", "ML_pelvis", "ML_hip", "ML_knee", "RL_pelvis", "RL_hip", "RL_knee"][::-1],
            "states": states[::-1]}).encode(),
        "gait_nan.json": json.dumps(doc).replace("[", "[NaN, ", 2).replace("[NaN, ", "[", 1).encode(),
        "gait_unknown_key.json": json.dumps({**doc, "colour": "red"}).encode(),
        "gait_ansi_name.json": json.dumps({**doc, "name": "evil\x1b[2J\x1b[31mred\nline2"}).encode(),
        "gait_bool_state.json": json.dumps({**doc, "states": [[True] * 9] + states[1:]}).encode(),
        # robot TOML
        "robot_bom.toml": b"\xef\xbb\xbf" + ROBOT.encode(),
        "robot_crlf.toml": ROBOT.replace("\n", "\r\n").encode(),
        "robot_femur_1e300.toml": ROBOT.replace("femur_mm = 57.0", "femur_mm = 1e300").encode(),
        "robot_step_90.toml": ROBOT.replace("step_deg = 4.5", "step_deg = 90.0").encode(),
        "robot_name_newline.toml": ROBOT.replace('name = "ch3r"', 'name = "ch3r\\n=1+1"').encode(),
        "robot_name_ansi.toml": ROBOT.replace('name = "ch3r"', 'name = "\\u001b[31mred"').encode(),
        "robot_nested.toml": ROBOT.encode() + b"\nx = " + b"[" * 3000 + b"]" * 3000 + b"\n",
        "robot_mount_1e9.toml": ROBOT.replace("-30.0, -90.0", "-1e9, -90.0").encode(),
    }
    return out


#: file -> "ok" or the words its one-line error must contain
EXPECT = {
    "gait_sorted_by_label.csv": "ok", "gait_columns_reordered.csv": "ok", "gait_cr_only.csv": "ok",
    "gait_crlf_bom.csv": "ok", "gait_unknown_label.csv": "unknown servo", "gait_duplicate_label.csv": "appears twice",
    "gait_some_labels.csv": "label every row or none", "gait_bad_header.csv": "header must be",
    "gait_state_1e300.csv": "outside 0..19", "gait_formula_name.csv": "header must be",
    "gait_binary.csv": "binary file", "gait_latin1.csv": "not UTF-8",
    "gait_ok.json": "ok", "gait_state_huge.json": "digits", "gait_duplicate_key.json": "duplicate key",
    "gait_version_2.json": "version 2", "gait_servos_wrong.json": "'servos' must name the 18 servos",
    "gait_servos_reordered.json": "ok", "gait_nan.json": "NaN", "gait_unknown_key.json": "unknown key 'colour'",
    "gait_ansi_name.json": "ok", "gait_bool_state.json": "not an integer state",
    "robot_bom.toml": "ok", "robot_crlf.toml": "ok", "robot_femur_1e300.toml": "femur_mm must be in 1..2000",
    "robot_step_90.toml": "step_deg must be in", "robot_name_newline.toml": "printable characters on one line",
    "robot_name_ansi.toml": "printable characters", "robot_nested.toml": "TOML",
    "robot_mount_1e9.toml": "leg_mount_deg[0] (FR) must be in",
}

if __name__ == "__main__":
    for name, data in files().items():
        (HERE / name).write_bytes(data)
    print(f"wrote {len(files())} files to {HERE}")
