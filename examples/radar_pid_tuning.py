"""Tune the radar's elevation servo in python-control, then check the Exudyn model's closed loop against control.feedback.

1. Design: the elevation axis alone is a rigid inertia J (the dish about its
   elevation axis), P(s) = 1 / (J s^2). A PID places the closed loop's poles
   of J s^3 + kd s^2 + kp s + ki at (s + a)(s^2 + 2 zeta omega s + omega^2);
   its derivative gets a filter of time constant 1 / (10 omega).
2. The radar (models/radar.py) with these PID servos on both axes (the
   azimuth servo keeps its gains and gets the same integral action and
   filter): Exudyn's model couples the axes through the flexible mast.
3. Check: the Exudyn model's open loop (servos removed), exported with
   ``to_statespace`` from the two servo torques to the two angles, closed in
   python-control by the two PIDs (``control.feedback``), has the poles that
   exumodal finds as the closed-loop modes of the Exudyn model itself.

Needs python-control: pip install "exumodal[control]".
"""

import control
import exudyn as exu
import numpy as np

import exumodal
from exumodal.models import radar

J_ELEVATION = 300.0  # the dish's moment of inertia about its elevation axis [kg m^2] (radar.build's default)
OMEGA, ZETA, INTEGRATOR = 2 * np.pi * 1.25, 0.6, 2.0  # the elevation loop's design: 1.25 Hz, zeta 0.6, a = 2 1/s


def tune(inertia, omega, zeta, a):
    """kp, ki, kd of J s^3 + kd s^2 + kp s + ki = J (s + a)(s^2 + 2 zeta omega s + omega^2), and a derivative filter."""
    _, c2, c1, c0 = inertia * np.polymul([1.0, a], [1.0, 2 * zeta * omega, omega**2])
    return dict(kp=c1, ki=c0, kd=c2, derivative_filter=1.0 / (10.0 * omega))


def pid(kp, ki, kd, derivative_filter):
    s = control.tf("s")
    return kp + ki / s + kd * s / (1 + derivative_filter * s)


def main():
    gains = tune(J_ELEVATION, OMEGA, ZETA, INTEGRATOR)
    design = control.feedback(control.tf([1.0], [J_ELEVATION, 0.0, 0.0]), pid(**gains))
    print("design (rigid elevation axis) poles:", np.sort_complex(design.poles()).round(4))

    container = exu.SystemContainer()
    mbs = container.AddSystem()
    azimuth_ki = 0.5 * 2.4e4  # the azimuth servo's kp = 2.4e4 N m/rad, with integral action on a 2 s scale
    handles = radar.build(mbs, elevation_kp=gains["kp"], elevation_ki=gains["ki"], elevation_kd=gains["kd"],
                          azimuth_ki=azimuth_ki, derivative_filter=gains["derivative_filter"])
    closed_loop = exumodal.modal_analysis(mbs)  # the initial state, at rest and balanced, is an equilibrium
    print(closed_loop.table())

    angles = [str(handles.label(axis)) for axis in ("azimuth", "elevation")]
    plant = exumodal.linearize(mbs, include_controllers=False).to_statespace(inputs=angles, outputs=angles, name="radar")
    servo_gains = [dict(kp=2.4e4, ki=azimuth_ki, kd=3.8e3, derivative_filter=gains["derivative_filter"]), gains]
    servos = control.append(*(control.ss(pid(**axis)) for axis in servo_gains))
    poles = control.feedback(plant, servos, sign=-1).poles()
    expected = np.sort_complex(poles[poles.imag >= 0])
    mismatch = np.max(np.abs(np.sort_complex(closed_loop.eigenvalues) - expected) / np.abs(expected))
    print(f"Exudyn closed loop against control.feedback of its open loop: largest relative difference {mismatch:.1e}")
    return closed_loop, expected, mismatch


if __name__ == "__main__":
    main()
