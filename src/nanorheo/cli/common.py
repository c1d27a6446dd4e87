"""Helpers the command modules share: number lists, base configs, health lines."""

from __future__ import annotations

from nanorheo.core.errors import NanorheoError


def numbers(text: str, field: str, kind=float) -> list:
    """Comma-separated numbers of a CLI option, or a one-line error naming it."""
    try:
        return [kind(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise NanorheoError(f"{field} = {text!r}: must be comma-separated "
                            f"{'integers' if kind is int else 'numbers'}") from None


def int_list(text: str, field: str) -> list[int]:
    values = numbers(text, field, int)
    if not values or min(values) < 1:
        raise NanorheoError(f"{field} = {text!r}: must be positive integers")
    return values


def base_config(path: str | None) -> dict | None:
    """A study's base TOML as a config dict, or None (the study's built-in default)."""
    from nanorheo.io import config as cfg

    return cfg.load(path).model_dump(mode="json", exclude_none=True) if path else None


def health_lines(health: dict) -> None:
    """The health status and one line per check that is not ok."""
    from nanorheo.health import warning_line

    print(f"health {health['status']}: {len(health['checks'])} checks (docs/health.md)")
    for c in health["checks"]:
        if c["status"] != "ok":
            print(warning_line(c))


def point_health(points: list[dict], key: str) -> None:
    """One WARNING line per study point whose run's health is not ok."""
    for p in points:
        for line in p.get("health_warnings", []):
            print(f"{key} {p[key]:.4g}: {line}")


def print_table(rows: list[dict], columns: list[tuple[str, str, int, str]]) -> None:
    """A header line and one line per row; ``columns``: (header, key, width, format spec)."""
    print(" ".join(f"{head:>{width}s}" for head, _, width, _ in columns))
    for r in rows:
        print(" ".join(f"{r[key]:{width}{spec}}" for _, key, width, spec in columns))
