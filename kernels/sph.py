"""Wendland C2 smoothing kernel (METHOD.md §1), support radius 2h, in float64."""

import warp as wp

wp.set_module_options({"enable_backward": False})

PI = wp.constant(wp.float64(3.141592653589793))


@wp.func
def wendland_c2(r: wp.float64, h: wp.float64) -> wp.float64:
    """W(q) = a3 (1 - q/2)^4 (2q + 1), q = r/h, a3 = 21 / (16 pi h^3)  [1/m^3]."""
    q = r / h
    if q >= wp.float64(2.0):
        return wp.float64(0.0)
    a3 = wp.float64(21.0) / (wp.float64(16.0) * PI * h * h * h)
    t = wp.float64(1.0) - wp.float64(0.5) * q
    return a3 * t * t * t * t * (wp.float64(2.0) * q + wp.float64(1.0))


@wp.func
def wendland_c2_grad(d: wp.vec3d, h: wp.float64) -> wp.vec3d:
    """Gradient of W with respect to X_a, d = X_a - X_b  [1/m^4].

    grad_a W = -(5 a3 / h^2) (1 - q/2)^3 d, written without dividing by r.
    """
    r = wp.length(d)
    q = r / h
    if q >= wp.float64(2.0):
        return wp.vec3d(wp.float64(0.0), wp.float64(0.0), wp.float64(0.0))
    a3 = wp.float64(21.0) / (wp.float64(16.0) * PI * h * h * h)
    t = wp.float64(1.0) - wp.float64(0.5) * q
    return (-wp.float64(5.0) * a3 * t * t * t / (h * h)) * d
