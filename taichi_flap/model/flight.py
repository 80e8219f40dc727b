"""Flight modes (thesis 3.4.1, 3.5): what is minimised and what is constrained.

A mode turns the engine's per-particle figures into the (cost, violation) pair that the optimiser
minimises under Deb's feasibility rule (taichi_flap.optimise.pso). Constraint violations are normalised so
that each is dimensionless and comparable: a shortfall of L/W of 0.1 weighs like a power excess
of 10 % of the available power.

The body (model.Body, `insect.body` in a case) has the parasite drag D_body = 1/2 rho V^2 S C_D at
the case's speed (docs/MODEL.md section 14); D/W below is D_body / (m g), 0 in hover and without a
body. T is the wings' thrust along the flight direction (Eq. 3-49). Trim: the horizontal force
T - D_body must vanish within the trim tolerance tau (`thrust_to_weight_tolerance`, 0.02 W).

- hover: minimise P/W (W/kg of insect) subject to L/W >= L_min (1 by default), |T/W| <= tau (the
  insect hovers in place: trimmed) and P/W <= available power (90 W/kg: 60 % flight-muscle ratio x
  150 W/kg, 3.4.1).
- level flight at V, objective `min_power` (the hawk-moth cases): minimise P/W subject to
  L/W >= L_min, D/W <= T/W <= D/W + tau (the thrust balances the body drag: steady level flight,
  trimmed) and P/W <= available power. Reported too: eta = T V / P (Eq. 3-47).
- level flight at V, objective `max_efficiency` (the dragonfly cases, 4.2.1): maximise
  eta = T V / P (Eq. 3-47) under the same constraints. The upper trim bound is what makes this
  level flight: without it the efficiency rewards thrust in excess of the drag, i.e. acceleration
  (the thesis's wing-only optima carry T/W 0.9-1.3).
- accelerating flight (objective `max_excess_force`, 3.5, 4.2.2): maximise the attainable specific
  excess force F_a = sqrt(F_v^2 + F_h^2) (Eqs. 3-48..3-52) with the horizontal excess net of the
  body drag, F_v = L/W - 1, F_h = (T - D_body)/W, subject to P/W <= available power, F_v >= 0 and
  F_h >= 0 (the insect accelerates up and forward, as in Figures 4-12, 4-13). F_a is also the
  acceleration in g.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .insect import GRAVITY, Insect, FlightCondition, body_drag

DEFAULT_OBJECTIVES = {"hover": "min_power", "level": "min_power", "accelerating": "max_excess_force"}
FLIGHT_MODES = tuple(DEFAULT_OBJECTIVES)  # the optimisation modes of a case
GOALS = {"min_power": "minimise P/W (W/kg)", "max_efficiency": "maximise eta = T V / P (Eq. 3-47)",
         "max_excess_force": "maximise F_a = sqrt(F_v^2 + F_h^2) (Eq. 3-52)"}
OBJECTIVES = tuple(GOALS)
LIFT_TO_WEIGHT_MIN = 1.0  # L/W >= 1: the wings carry the weight (3.4.1)
AVAILABLE_POWER_W_PER_KG = 90.0  # 60 % flight-muscle ratio x 150 W/kg (3.4.1)
# trim tolerance tau on the horizontal force |T - D_body|/W: a residual of 0.02 W accelerates the
# insect at 0.02 g (0.2 m/s^2), which a tilt of the resultant by 1.1 deg cancels; the same order as
# the 0.5 % grid error allowed on L/W (search_margin), while a much thinner band would leave the
# swarm few feasible particles (a setting: optimise.thrust_to_weight_tolerance)
THRUST_TO_WEIGHT_TOLERANCE = 0.02


@dataclass(frozen=True)
class FlightMode:
    name: str  # "hover", "level" or "accelerating"
    speed: float = 0.0  # m/s
    lift_to_weight_min: float = LIFT_TO_WEIGHT_MIN
    available_power_W_per_kg: float = AVAILABLE_POWER_W_PER_KG
    body_drag_to_weight: float = 0.0  # D_body/W at this speed (model.body_drag; 0 in hover, without a body)
    thrust_to_weight_tolerance: float = THRUST_TO_WEIGHT_TOLERANCE  # tau: trim band on (T - D_body)/W
    trim_margin: float = 0.0  # the band narrowed by this on each side (a coarse search grid, optimisation.py)
    objective: str = OBJECTIVES[0]  # or "max_efficiency", "max_excess_force"

    def cost_and_violation(self, figures: dict):
        """Batch of engine figures -> (cost, violation), both shape (P,)."""
        lift_to_weight = figures["lift_to_weight"]
        thrust_to_weight = figures["thrust_to_weight"]
        power_per_kg = figures["power_total_per_kg"]
        power_max = self.available_power_W_per_kg
        violation = np.maximum(0.0, power_per_kg - power_max) / power_max
        net_thrust = thrust_to_weight - self.body_drag_to_weight  # (T - D_body)/W
        tau, margin = self.thrust_to_weight_tolerance, self.trim_margin
        if self.objective == "max_excess_force":
            violation = violation + np.maximum(0.0, 1.0 - lift_to_weight) + np.maximum(0.0, -net_thrust)
            cost = -excess_force(lift_to_weight, net_thrust)  # Eq. 3-52 with F_h net of the body drag, maximised
        else:
            violation = violation + np.maximum(0.0, self.lift_to_weight_min - lift_to_weight)
            if self.name == "level":  # trimmed: D/W <= T/W <= D/W + tau
                violation = (violation + np.maximum(0.0, margin - net_thrust)
                             + np.maximum(0.0, net_thrust - (tau - margin)))
            else:  # hover: |T/W| <= tau
                violation = violation + np.maximum(0.0, np.abs(net_thrust) - (tau - margin))
            if self.objective == "max_efficiency":
                cost = -propulsive_efficiency(thrust_to_weight, power_per_kg, self.speed)  # Eq. 3-47, maximised
            else:
                cost = power_per_kg
        cost = np.where(np.isfinite(cost), cost, np.inf)
        violation = np.where(np.isfinite(violation), violation, np.inf)
        return cost, violation

    def objective_and_constraints(self, figures: dict):
        """Batch of engine figures -> (cost (P,), constraint values (P, m)), c >= 0 feasible: the
        smooth constraints behind cost_and_violation's violation, for a gradient method
        (taichi_flap.optimise.polish). Names and units: ``constraint_names``."""
        lift_to_weight = np.asarray(figures["lift_to_weight"], float)
        net_thrust = np.asarray(figures["thrust_to_weight"], float) - self.body_drag_to_weight
        power_per_kg = np.asarray(figures["power_total_per_kg"], float)
        cost, _ = self.cost_and_violation(figures)
        tau, margin = self.thrust_to_weight_tolerance, self.trim_margin
        power = self.available_power_W_per_kg - power_per_kg
        if self.objective == "max_excess_force":
            columns = [lift_to_weight - 1.0, net_thrust, power]
        elif self.name == "level":
            columns = [lift_to_weight - self.lift_to_weight_min, net_thrust - margin, (tau - margin) - net_thrust,
                       power]
        else:
            columns = [lift_to_weight - self.lift_to_weight_min, net_thrust + (tau - margin),
                       (tau - margin) - net_thrust, power]
        return cost, np.stack(columns, axis=1)

    def constraint_names(self) -> tuple:
        """((name, unit), ...) of the columns of objective_and_constraints (a multiplier's unit is
        the objective's per the constraint's)."""
        if self.objective == "max_excess_force":
            return (("F_v = L/W - 1 >= 0", "L/W"), ("F_h = T/W - D/W >= 0", "T/W"),
                    ("P/W <= available power", "W/kg"))
        if self.name == "level":
            return (("L/W >= L_min", "L/W"), ("T/W >= D/W", "T/W"), ("T/W <= D/W + tau", "T/W"),
                    ("P/W <= available power", "W/kg"))
        return (("L/W >= L_min", "L/W"), ("T/W >= -tau", "T/W"), ("T/W <= tau", "T/W"),
                ("P/W <= available power", "W/kg"))

    def describe(self) -> dict:
        out = {"mode": self.name, "objective": self.objective, "goal": GOALS[self.objective],
               "subject_to": [f"P/W <= {self.available_power_W_per_kg} W/kg"]}
        drag = self.body_drag_to_weight
        tau = self.thrust_to_weight_tolerance
        if self.objective == "max_excess_force":
            out["subject_to"] += ["F_v = L/W - 1 >= 0", f"F_h = T/W - D/W >= 0 (D/W = {drag:.6g}, body drag)"]
        else:
            out["subject_to"].append(f"L/W >= {self.lift_to_weight_min}")
            if self.name == "level":
                out["subject_to"].append(f"{drag:.6g} <= T/W <= {drag + tau:.6g} (D/W = {drag:.6g}, body drag; "
                                         f"trim tolerance {tau})")
            else:
                out["subject_to"].append(f"|T/W| <= {tau} (trim tolerance)")
        return out


def excess_force(lift_to_weight, net_thrust_to_weight):
    """Eqs. 3-48..3-52: F_v = L/W - 1, F_h = (T - D_body)/W, F_a = sqrt(F_v^2 + F_h^2) (= acceleration in g)."""
    return np.hypot(np.asarray(lift_to_weight) - 1.0, np.asarray(net_thrust_to_weight))


def derived_figures(lift_to_weight, thrust_to_weight, power_per_kg, speed, body_drag_to_weight=0.0) -> dict:
    """The figures of 3.5 for one evaluated parameter set; the horizontal excess force is net of the
    body drag D_body/W at this speed."""
    net_thrust = thrust_to_weight - body_drag_to_weight
    out = {"body_drag_to_weight": float(body_drag_to_weight),
           "specific_excess_force_vertical": float(lift_to_weight - 1.0),
           "specific_excess_force_horizontal": float(net_thrust),
           "specific_excess_force": float(excess_force(lift_to_weight, net_thrust)),
           "acceleration_g": float(excess_force(lift_to_weight, net_thrust))}
    if speed > 0:
        out["propulsive_efficiency"] = float(propulsive_efficiency(thrust_to_weight, power_per_kg, speed))
    return out


def propulsive_efficiency(thrust_to_weight, power_per_kg, speed, gravity=GRAVITY):
    """Eq. 3-47: eta = T V / P, with T/W and P/m given: eta = (T/W) g V / (P/m)."""
    power = np.asarray(power_per_kg, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(power > 0, np.asarray(thrust_to_weight) * gravity * speed / power, 0.0)


def body_drag_to_weight(insect: Insect, flight: FlightCondition, gravity=GRAVITY) -> float:
    """D_body / W at the flight condition's speed and air density (model.body_drag)."""
    return body_drag(insect.body, flight.air_density, flight.speed) / (insect.body_mass * gravity)
