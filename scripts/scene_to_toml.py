#!/usr/bin/env python3
"""Converts a scene in the old `key value` format (before scenes became TOML) to TOML on stdout:
quoted strings, lists as arrays (seeds "1-5" as [1, 2, 3, 4, 5], ncc yes/no as booleans), and the
static_vs_md job's q_max, dq and inertia, zeta in its [static] and [md] sections. Comments are
kept. Usage: scripts/scene_to_toml.py OLD.scene > NEW.toml   (docs/reference/scenes.md)"""
import re
import sys
import tomllib

STRINGS = {"job", "title", "state", "states", "out", "size_distribution"}
INTEGERS = {"grains", "seed", "max_steps", "prepare_max_steps"}
FLAGS = {"plot_rescaled"}
# Lists of the triax job (in the other jobs inertia and zeta are single numbers).
TRIAX_LISTS = {"protocols": "string", "seeds": "seeds", "pressures": "number", "inertia": "number",
               "zeta": "number", "reverse_at": "number", "ladder": "number", "ncc": "flag"}
SECTIONS = {"static_vs_md": {"q_max": "static", "dq": "static", "inertia": "md", "zeta": "md"}}


def number(text):
    try:
        tomllib.loads(f"x = {text}")
        return text
    except tomllib.TOMLDecodeError:
        return repr(float(text))


def flag(text):
    if text not in ("yes", "no", "true", "false", "1", "0"):
        raise ValueError(f"not yes or no: {text!r}")
    return "true" if text in ("yes", "true", "1") else "false"


def seeds(text):
    out = []
    for item in text.split(","):
        first, _, last = item.partition("-")
        out.extend(range(int(first), int(last or first) + 1))
    return out


def value(job, key, text):
    kind = TRIAX_LISTS.get(key) if job == "triax" else None
    if kind == "seeds":
        return "[" + ", ".join(str(s) for s in seeds(text)) + "]"
    if kind:
        items = text.split(",")
        conv = {"string": lambda t: f'"{t}"', "number": number, "flag": flag}[kind]
        return "[" + ", ".join(conv(t) for t in items) + "]"
    if key in STRINGS:
        return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if key in INTEGERS:
        return str(int(text))
    if key in FLAGS:
        return flag(text)
    return number(text)


def convert(lines):
    job = "compress"
    for line in lines:
        words = line.split("#")[0].split()
        if len(words) == 2 and words[0] == "job":
            job = words[1]
    top, sections = [], {}
    for number_, line in enumerate(lines, 1):
        body, hash_, comment = line.rstrip("\n").partition("#")
        words = body.split()
        if not words:
            top.append(line.rstrip("\n"))
            continue
        if len(words) != 2:
            raise ValueError(f"{number_}: expected `key value`, got {body.strip()!r}")
        key, text = words
        try:
            entry = (key, value(job, key, text), hash_ + comment)
        except ValueError as e:
            raise ValueError(f"{number_}: '{key}': cannot convert {text!r} ({e})") from None
        section = SECTIONS.get(job, {}).get(key)
        (sections.setdefault(section, []) if section else top).append(entry)
    width = max([len(e[0]) for e in top if isinstance(e, tuple)] +
                [len(e[0]) for s in sections.values() for e in s] + [0])
    def fmt(e):
        key, val, comment = e
        return f"{key:<{width}} = {val}" + (f"   {comment}" if comment else "")
    out = [fmt(e) if isinstance(e, tuple) else e for e in top]
    for name, entries in sections.items():
        out += ["", f"[{name}]"] + [fmt(e) for e in entries]
    text = "\n".join(out) + "\n"
    tomllib.loads(text)  # the result must be TOML
    return text


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    with open(sys.argv[1]) as f:
        try:
            sys.stdout.write(convert(f.readlines()))
        except ValueError as e:
            sys.exit(f"{sys.argv[1]}:{e}")
