"""A decentralized PI controller for loopbench's `python` controller type.

The same law and discretisation as the built-in `pid` with td = 0 (controllers/pid/README.md),
operation for operation, so that both give the same commands on the same loop:

    v(k)   = K (b r(k) - y(k)) + I(k)
    u(k)   = min(max(v(k), u_min), u_max)     (limits intersected with the command's range)
    I(k+1) = I(k) + (K h / T_i) e(k) + min(1, h / T_t) (u(k) - v(k)),   e = r - y

(forward-Euler integral, back-calculation anti-windup with the tracking time T_t = T_i).
Units: K in command unit per measurement unit, T_i in s; h is the controller period (s).

Scenario:

    [controller]
    type = "python"
    period = 1e-3
    module = "pi_controller.py"   # relative to the scenario file
    class = "PiController"
    [controller.params]
    k = 400.0
    ti = 0.5
"""

import math

import numpy as np


class PiController:
    """One PI loop per command u/E/Q, paired with r/E/<q> and y/E/<q> of the same element E."""

    # Every parameter with its default; configure() rejects any other key.
    DEFAULTS = {
        "k": 1.0,            # proportional gain K (command unit per measurement unit)
        "ti": 0.0,           # integral time T_i (s); 0 = no integral action
        "b": 1.0,            # set-point weight of the proportional term (-)
        "u_min": -math.inf,  # lower output limit (command unit)
        "u_max": math.inf,   # upper output limit (command unit)
    }

    def configure(self, channels, params):
        unknown = sorted(set(params) - set(self.DEFAULTS))
        if unknown:
            raise KeyError(f"unknown parameter(s) {', '.join(unknown)}; "
                           f"allowed: {', '.join(self.DEFAULTS)}")
        p = {**self.DEFAULTS, **params}
        for key, value in p.items():
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise TypeError(f"parameter {key} = {value!r}: expected a number")
        k, ti, b = float(p["k"]), float(p["ti"]), float(p["b"])
        if ti < 0:
            raise ValueError(f"parameter ti = {ti} s: must be >= 0 (0 = no integral action)")
        h = channels["period"]
        measurements, references = channels["measurements"], channels["references"]
        self.loops = []
        for iu, command in enumerate(channels["commands"]):
            element = command.split("/")[1]
            iy, ir = self._pair(element, measurements, references)
            c_min, c_max = channels["limits"][command]
            gain_i = k / ti if ti > 0 else 0.0
            tt = ti  # the built-in's default tracking time with td = 0
            self.loops.append({
                "iy": iy, "ir": ir, "iu": iu, "k": k, "b": b,
                "bi": gain_i * h,
                "br": min(1.0, h / tt) if gain_i != 0 else 0.0,
                "lo": max(float(p["u_min"]), c_min),
                "hi": min(float(p["u_max"]), c_max),
            })
        self.u = np.zeros(len(channels["commands"]))

    @staticmethod
    def _pair(element, measurements, references):
        """Indices of the measurement and reference of `element` with the same quantity."""
        for ir, ref in enumerate(references):
            _, e, q = ref.split("/")
            if e == element and f"y/{e}/{q}" in measurements:
                return measurements.index(f"y/{e}/{q}"), ir
        raise ValueError(f"no reference r/{element}/<q> with a measurement y/{element}/<q>; "
                         f"references: {', '.join(references) or '(none)'}; "
                         f"measurements: {', '.join(measurements) or '(none)'}")

    def reset(self):
        self.integral = [0.0] * len(self.loops)
        self.u[:] = 0.0

    def step(self, t, y, r):
        for i, l in enumerate(self.loops):
            yk, rk = float(y[l["iy"]]), float(r[l["ir"]])
            e = rk - yk
            v = l["k"] * (l["b"] * rk - yk) + self.integral[i]
            us = l["lo"] if v < l["lo"] else (l["hi"] if v > l["hi"] else v)
            self.u[l["iu"]] = us
            self.integral[i] += l["bi"] * e + l["br"] * (us - v)
        return self.u
