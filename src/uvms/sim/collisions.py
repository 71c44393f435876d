"""What whole-body contact records, as a run reports it (docs/contact.md, "Whole-body contact").

:meth:`uvms.sim.simulator.Simulator.collisions` gives the record: per body (but the
end-effector's) and object touched, the time of the first contact and the peak force. A run's
summary carries it as ``collisions``; a task that does not allow collisions fails with the
reason :func:`collision_reason`.
"""

from __future__ import annotations

from typing import Any


def collision_reason(records: list[dict[str, Any]]) -> str:
    """The one-line failure reason of a run with collisions: ``collision: <body> with object <k>
    at <t> s (peak <F> N), ...``, in order of first contact; "" without."""
    if not records:
        return ""
    parts = [
        f"{r['body']} with object {r['object']} at {r['first_time_s']:.2f} s (peak {r['peak_force_n']:.0f} N)"
        for r in records
    ]
    return "collision: " + ", ".join(parts)
