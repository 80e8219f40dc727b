"""Flight modes (thesis 3.4.1, 3.5): what is minimised and what is constrained.

A mode turns the engine's per-particle figures into the (cost, violation) pair that the optimiser
minimises under Deb's feasibility rule (taichi_flap.pso). Constraint violations are normalised so
that each is dimensionless and comparable: a shortfall of L/W of 0.1 weighs like a power excess
of 10 % of the available power.

- hover: minimise P/W (W/kg of insect) subject to L/W >= L_min (1 by default) and
  P/W <= available power (90 W/kg: 60 % flight-muscle ratio x 150 W/kg, 3.4.1).
- level flight at V: the thesis optimises the propulsive efficiency with L/W = 1; the wing-only
  model has no body drag, so T V / P says nothing useful at T = 0. We minimise P/W subject to
  L/W >= L_min, T/W >= D/W (the body drag to weight ratio, 0 by default: the wings must at least
  not pull the insect back) and P/W <= available power. Reported too: eta = T V / P (Eq. 3-47).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FlightMode:
    name: str  # "hover" or "level"
    speed: float = 0.0  # m/s
    lift_to_weight_min: float = 1.0
    available_power_W_per_kg: float = 90.0
    body_drag_to_weight: float = 0.0

    def cost_and_violation(self, figures: dict):
        """Batch of engine figures -> (cost, violation), both shape (P,)."""
        lw = figures["lift_to_weight"]
        pw = figures["power_total_per_kg"]
        violation = np.maximum(0.0, self.lift_to_weight_min - lw)
        violation = violation + np.maximum(0.0, pw - self.available_power_W_per_kg) / self.available_power_W_per_kg
        if self.name == "level":
            violation = violation + np.maximum(0.0, self.body_drag_to_weight - figures["thrust_to_weight"])
        cost = np.where(np.isfinite(pw), pw, np.inf)
        violation = np.where(np.isfinite(violation), violation, np.inf)
        return cost, violation

    def describe(self) -> dict:
        out = {"mode": self.name, "minimise": "P/W (W/kg)",
               "subject_to": [f"L/W >= {self.lift_to_weight_min}",
                              f"P/W <= {self.available_power_W_per_kg} W/kg"]}
        if self.name == "level":
            out["subject_to"].append(f"T/W >= {self.body_drag_to_weight} (body drag to weight)")
        return out


def propulsive_efficiency(thrust_to_weight, power_per_kg, speed, gravity=9.81):
    """Eq. 3-47: eta = T V / P, with T/W and P/m given: eta = (T/W) g V / (P/m)."""
    return np.asarray(thrust_to_weight) * gravity * speed / np.asarray(power_per_kg)
