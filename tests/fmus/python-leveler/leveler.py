"""The paper's plane law and piston PID as another tool's controller would be written with
pythonfmu (https://github.com/NTNU-IHB/PythonFMU): its own names, degrees and millimetres at its
interface, SI inside (the law itself: paper_law.py, levelsim's PayloadLeveler line for line), so
that a run through ``[controller]`` with a map can be compared with ours.

Build: ``pythonfmu build -f leveler.py paper_law.py`` (writes PyLeveler.fmu)."""
import math

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

from paper_law import PaperLaw

DEG = math.pi / 180.0
# the FMU's parameter names for levelsim's
PARAMETERS = {"rx": "robot_x", "ry": "robot_y", "cx": "centroid_x", "cy": "centroid_y",
              "stroke": "stroke", "mean": "mean_length", "Kp": "kp", "Ki": "ki", "Kd": "kd",
              "Fmax": "force_max", "Fbias": "force_bias", "gain": "leveling_gain",
              "period": "update_period", "ramp": "startup_rate", "max_err": "max_tilt_error",
              "preview_gain": "preview_gain", "tolerance": "startup_tolerance"}


class PyLeveler(Fmi2Slave):
    author = "levelsim tests"
    description = "The paper's plane law in Python (degrees and millimetres at the interface)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for n in ["roll_deg", "pitch_deg", "length_mm", "velocity_mm_s", "preview_roll_deg_s",
                  "preview_pitch_deg_s"]:
            setattr(self, n, 0.0)
            self.register_variable(Real(n, causality=Fmi2Causality.input))
        self.F, self.target_mm, self.clamped, self.ready = 0.0, 0.0, False, False
        self.register_variable(Real("F", causality=Fmi2Causality.output))
        self.register_variable(Real("target_mm", causality=Fmi2Causality.output))
        self.register_variable(Boolean("clamped", causality=Fmi2Causality.output))
        self.register_variable(Boolean("ready", causality=Fmi2Causality.output))
        defaults = {"rx": -0.5, "ry": 1.0, "cx": 0.0, "cy": 0.0, "stroke": 0.25, "mean": 0.125,
                    "Kp": 2000.0, "Ki": 400.0, "Kd": 100.0, "Fmax": 200.0, "Fbias": 0.0,
                    "gain": 0.3, "period": 0.02, "ramp": 0.02, "max_err": 0.0,
                    "preview_gain": 0.0, "tolerance": 0.002}
        for n, v in defaults.items():
            setattr(self, n, v)
            self.register_variable(Real(n, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable))
        self.law = 0
        self.register_variable(Integer("law", causality=Fmi2Causality.parameter,
                                       variability=Fmi2Variability.tunable))
        self.impl = None

    def do_step(self, t, dt):
        if self.impl is None:  # the parameters are set by now
            p = {ours: getattr(self, mine) for mine, ours in PARAMETERS.items()}
            p["mode"] = self.law
            self.impl = PaperLaw(p)
        force, target, saturated, active = self.impl.step(
            t, dt, self.roll_deg * DEG, self.pitch_deg * DEG, self.length_mm / 1000.0,
            self.velocity_mm_s / 1000.0, self.preview_roll_deg_s * DEG,
            self.preview_pitch_deg_s * DEG)
        self.F, self.target_mm = force, target * 1000.0
        self.clamped, self.ready = saturated, active
        return True
