"""Small tensor algebra on 3x3 float64 matrices."""

import warp as wp

wp.set_module_options({"enable_backward": False})


@wp.func
def identity3() -> wp.mat33d:
    """The 3x3 identity in float64."""
    return wp.identity(n=3, dtype=wp.float64)


@wp.func
def tensor_cross(A: wp.mat33d, B: wp.mat33d) -> wp.mat33d:
    """Tensor cross product (A x B)_iJ = e_ijk e_JKL A_jK B_kL (Bonet et al.).

    With j, k the cyclic successors of i and K, L those of J, the 36 non-zero terms reduce to
    A_jK B_kL - A_kK B_jL - A_jL B_kK + A_kL B_jK. Check: I x G = tr(G) I - G^T.
    """
    C = wp.mat33d()
    for i in range(3):
        j = (i + 1) % 3
        k = (i + 2) % 3
        for J in range(3):
            K = (J + 1) % 3
            L = (J + 2) % 3
            C[i, J] = A[j, K] * B[k, L] - A[k, K] * B[j, L] - A[j, L] * B[k, K] + A[k, L] * B[j, K]
    return C


@wp.func
def deviator(A: wp.mat33d) -> wp.mat33d:
    """dev A = A - tr(A)/3 I."""
    return A - (wp.trace(A) / wp.float64(3.0)) * identity3()


@wp.func
def frobenius(A: wp.mat33d) -> wp.float64:
    """Frobenius norm |A| = sqrt(A : A)."""
    return wp.sqrt(wp.ddot(A, A))
