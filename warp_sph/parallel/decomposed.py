"""A run decomposed over several ranks (docs/METHOD.md §13): each rank steps a :class:`Simulation` of the particles
it owns and of a halo of the others' within reach, the halo rows refreshed from their owners where a pass reads a
neighbour's value; global sums run in rank order.

    mpiexec -n 2 python my_scene.py         (a script that steps DecomposedSimulation(scene, settings))

Each rank's rows are in the body's order (owned and halo rows interleaved), so every owned particle sees its
neighbours in the order of the single-rank run and sums them in that order: the particle state is that of the
single-rank run to the bit. Sums over particles (energies, die forces) add each rank's share in rank order, so
they agree with the single-rank run to round-off.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
import warp as wp

from warp_sph.errors import InputError, SimulationError
from warp_sph.kernels import neighbours, reduce
from warp_sph.parallel.comm import Comm
from warp_sph.parallel.decomposition import Slabs, slabs_by_count
from warp_sph.parallel.halo import HaloExchange
from warp_sph.scene import Scene
from warp_sph.settings import SolverSettings
from warp_sph.solver import checkpoint
from warp_sph.solver.diagnostics import Reductions
from warp_sph.solver.neighbours import grid_dimension
from warp_sph.solver.simulation import Simulation


class OwnedReductions(Reductions):
    """Sums over the particles this rank owns (its halo rows left out), then over the ranks in rank order.

    Args:
        n: Rows of this rank.
        owned: 1.0 on the rows this rank owns, 0.0 on its halo rows (on the device).
        comm: The ranks.
    """

    def __init__(self, n: int, owned: wp.array, comm: Comm) -> None:
        super().__init__(n)
        self.owned, self.comm = owned, comm
        self._scratch = {wp.float64: wp.zeros(n, dtype=wp.float64), wp.vec3d: wp.zeros(n, dtype=wp.vec3d)}

    def sum(self, arr: wp.array) -> float | np.ndarray:
        """The sum of a float64 or vec3d per-particle array over the whole body."""
        out = self._scratch[arr.dtype]
        reduce.eval_masked_rows(arr, self.owned, out)
        return self.comm.sum(super().sum(out))


UNSUPPORTED = (
    ("reorder_interval", "re-sorting the rows (solver.reorder_interval)"),
    ("angular_momentum_projection", "the angular-momentum projection"),
)


class DecomposedSimulation:
    """One rank's part of a run over ``comm.size`` ranks.

    Args:
        scene: The whole scene (every rank builds the same one).
        settings: The solver settings (the same on every rank); ``device`` ``cuda`` puts each rank on a GPU of
            its host (``cuda:<local rank>``).
        comm: The ranks (default: MPI's world).
        margin: How far [m] beyond the kernel support the halo reaches (default dx; with a Verlet skin, the skin):
            the halo and the owners stay valid while no particle has moved more than half of it since the last
            decomposition; then the particles move to their new owners, with all their state, and the halos are
            rebuilt (with a skin: where the candidates are rebuilt).

    Raises:
        InputError: Before any work, for more ranks than particles or a rank left without particles, and for
            what the decomposition does not handle yet (re-sorted rows, the angular projection).
    """

    def __init__(
        self, scene: Scene, settings: SolverSettings, comm: Comm | None = None, margin: float | None = None
    ) -> None:
        self.comm = comm or Comm()
        self.scene, self.body = scene, scene.body
        for key, what in UNSUPPORTED:
            value = getattr(settings, key, None)
            if value:
                raise InputError(f"a decomposed run does not handle {what} yet: run it on one rank.")
        if settings.kernel_stretch > 1.0:
            raise InputError("a decomposed run does not handle the stretch-following kernel (solver.kernel_stretch) "
                             "yet: run it on one rank.")  # fmt: skip
        self.support = 2.0 * settings.h_over_dx * self.body.dx
        self.margin = float(self.body.dx if margin is None else margin)
        self.skin = settings.verlet_skin * self.body.dx
        if self.skin > 0:  # the halo holds the candidates (support + skin); new ones where the skin's check rebuilds
            self.margin = self.skin
        if not self.margin > 0:
            raise InputError(f"margin = {self.margin} m must be positive (default: dx).")
        # one hash grid for every rank (its size sets the order in which a query meets the particles)
        kpos = self.body.kernel_positions if self.body.kernel_positions is not None else self.body.positions
        dim = grid_dimension(kpos, self.support, settings.grid_dim)
        self.settings = dataclasses.replace(settings, grid_dim=dim, device=self.comm.device(settings.device))
        mat = scene.material
        rho0 = mat.rho0 * settings.mass_scaling
        v0 = scene.velocity0()
        self.v0 = v0
        self.kinetic0 = float(0.5 * np.sum(rho0 * self.body.volumes * np.sum(v0 * v0, axis=1)))
        self.decompositions = 0
        # every rank holds the whole body at the start: each sends a share of it to the first decomposition
        share = np.arange(self.comm.rank, self.body.count, self.comm.size)
        state = {"ids": share, "positions": kpos[share], "arrays": None}
        # each prescribed set as a mask over the body (a rank keeps the sets it holds particles of)
        self.prescribed_masks = {pv.name: pv.mask(self.body.positions) for pv in scene.prescribed}
        self._decompose(state, None)

    # ------------------------------------------------------------------ decomposition
    @property
    def width(self) -> float:
        """The halo's reach beyond a slab [m]: the kernel support and the margin."""
        return self.support + self.margin

    def _slabs(self, ids: np.ndarray, coords: np.ndarray) -> Slabs:
        """Slabs by count from every rank's owned particles (their positions, gathered in the body's order)."""
        parts = self.comm.allgather((ids, coords))
        order = np.argsort(np.concatenate([p[0] for p in parts]))
        return slabs_by_count(np.concatenate([p[1] for p in parts])[order], self.comm.size)

    def _decompose(self, state: dict[str, Any], where: dict[str, Any] | None) -> None:
        """Owners and halos from the owned particles' positions in ``state`` (their ids, their kernel coordinates:
        the reference positions the neighbour lists are built on, and, after the first, their committed arrays), the
        particles sent to the ranks that own or need them, and this rank's Simulation built on its rows; ``where``:
        where the run stands (time, steps, dies; None at the start)."""
        comm = self.comm
        ids, x = state["ids"], state["positions"]
        self.slabs = self._slabs(ids, x)
        owner_now = self.slabs.owners(x)
        # each owned particle goes to its (new) owner and to every rank whose halo it falls in
        dests = []
        for r in range(comm.size):
            dests.append((owner_now == r) | self.slabs.halo(x, r, self.width))
        arrays = state["arrays"]
        sent = comm.alltoall(
            [(ids[m], owner_now[m], None if arrays is None else {k: v[m] for k, v in arrays.items()}) for m in dests]
        )
        local_ids = np.concatenate([s[0] for s in sent])
        order = np.argsort(local_ids)
        self.ids = local_ids[order]
        self.owner = np.concatenate([s[1] for s in sent])[order]
        if len(np.unique(self.ids)) != len(self.ids):
            raise RuntimeError("a particle reached a rank twice in the decomposition")
        local_scene = dataclasses.replace(
            self.scene,
            body=self.body.subset(self.ids),
            initial_velocity=self.v0[self.ids],
            prescribed=self._local_prescribed(),
        )
        sim = Simulation(local_scene, self.settings)
        if arrays is not None:  # the committed state of the particles, and where the run stands
            rows = {k: np.concatenate([s[2][k] for s in sent])[order] for k in sent[0][2]}
            sim.state.load({k: v for k, v in rows.items() if not k.startswith(("die_force_", "heat_"))})
            if sim.heat is not None:
                sim.heat.load({k[5:]: v for k, v in rows.items() if k.startswith("heat_")})
            for k, f in enumerate(sim.dies.rows()):
                f.assign(rows[f"die_force_{k}"])
        if where is not None:
            sim.t, sim.step_count, sim.wall_s = where["t"], where["step_count"], where["wall_s"]
            sim.run_options = where["run_options"]
            sim.dies.points = [np.array(p, dtype=float) for p in where["die_points"]]
            if "info" in where:
                sim.info = where["info"]
            sim.reference_fresh = where["reference_fresh"]
        sim.kinetic0 = self.kinetic0
        owned = (self.owner == comm.rank).astype(np.float64)
        with wp.ScopedDevice(sim.device):
            self.owned = wp.array(owned, dtype=wp.float64)
            sim.reductions = OwnedReductions(sim.n, self.owned, comm)
        sim.integrator.halo = HaloExchange(comm, sim.particles, self.ids, self.owner)
        sim.time_step.global_min = comm.min
        if sim.heat is not None:  # the conduction's stable step of the whole body; its reports over the ranks
            sim.time_step.thermal = sim.heat.time_step = comm.min(sim.heat.time_step)
            sim.heat.owned = owned > 0
            sim.heat.combine = lambda how, value: getattr(comm, how)(value)
        if where is not None and not sim.reference_fresh:  # a kept reference (reference_interval != 1): its lists
            sim.update_neighbours()
        self.sim = sim
        self.owned_rows = np.flatnonzero(owned > 0)
        with wp.ScopedDevice(sim.device):  # where the rows were, for the margin's check after each step (on the device)
            self.k_at_decomposition = wp.clone(sim.particles.K)
            self._minus_moved = wp.zeros(sim.n, dtype=wp.float64)
            self._partial_moved = wp.zeros(sim.reductions.n_chunks, dtype=wp.float64)
        self.decompositions += 1

    def _local_prescribed(self) -> list:
        """The scene's prescribed-velocity sets restricted to this rank's rows (the sets it holds particles of)."""
        local = []
        for pv in self.scene.prescribed:
            mask = self.prescribed_masks[pv.name]
            here = mask[self.ids]
            if not here.any():
                continue
            velocity = pv.velocity
            if pv.per_particle:  # one velocity per selected particle: those of this rank's rows
                rows = np.searchsorted(np.flatnonzero(mask), self.ids[here])  # their places among the selected
                velocity = np.asarray(pv.velocity, dtype=float)[rows]
            local.append(dataclasses.replace(pv, selection=here, velocity=velocity))
        return local

    def _largest_move(self) -> float:
        """max_a |K_a - K_a at the decomposition| [m] over this rank's rows (owned and halo: every rank's largest
        over its rows gives the largest over the body), a chunked minimum of the negated distances on the device."""
        sim = self.sim
        with wp.ScopedDevice(sim.device):
            neighbours.eval_displacement_since_build(sim.particles.K, self.k_at_decomposition, self._minus_moved)
            reduce.eval_chunk_min(self._minus_moved, sim.reductions.chunk, self._partial_moved)
        return -float(np.min(self._partial_moved.numpy()))

    def _redecompose_if_needed(self) -> None:
        """A new decomposition once some particle has moved more than half the margin since the last; with a
        Verlet skin, exactly where the single-rank run would rebuild its candidates (the skin is the margin)."""
        sim = self.sim
        if self.skin > 0:
            if not self.comm.any(sim.neighbour_search.candidates_due(sim.particles.K)):
                return
        elif self.comm.max(self._largest_move()) <= 0.5 * self.margin:
            return
        x = sim.particles.K.numpy()[self.owned_rows]
        committed = self.sim.state.committed()
        arrays = {k: v[self.owned_rows] for k, v in committed.items()}
        for k, f in enumerate(self.sim.dies.rows()):
            arrays[f"die_force_{k}"] = f.numpy()[self.owned_rows].copy()
        if self.sim.heat is not None:
            arrays.update({f"heat_{k}": v[self.owned_rows] for k, v in self.sim.heat.committed().items()})
        state = {"ids": self.ids[self.owned_rows], "positions": x, "arrays": arrays}
        old = self.sim
        where = {"t": old.t, "step_count": old.step_count, "wall_s": old.wall_s, "run_options": old.run_options,
                 "die_points": old.dies.points, "info": old.info, "reference_fresh": old.reference_fresh}  # fmt: skip
        self._decompose(state, where)

    def restore(self, path: str | Path) -> None:
        """Continue from a checkpoint of the same scene, written on any number of ranks (one included)."""
        path = Path(path)
        if not path.is_file():
            raise InputError(f"no checkpoint at '{path}': resume from the --out folder of an earlier run.")
        share = np.arange(self.comm.rank, self.body.count, self.comm.size)
        with np.load(path) as data:
            meta = json.loads(str(data["meta"]))
            if meta["scene"] != self.scene.name or meta["particles"] != self.body.count:
                raise InputError(
                    f"checkpoint '{path}' is of scene '{meta['scene']}' with {meta['particles']} particles, not "
                    f"'{self.scene.name}' with {self.body.count}: resume with the same scene and --dx."
                )
            if "row_order" in data.files:
                raise InputError(f"checkpoint '{path}' has re-sorted rows: resume it on one rank.")
            arrays = {}
            for k in data.files:
                if k.startswith("state_"):
                    arrays[k[6:]] = data[k][share]
                elif k.startswith(("die_force_", "heat_")):
                    arrays[k] = data[k][share]
        kernel = self.body.kernel_positions[share] if self.body.kernel_positions is not None else arrays["X"]
        where = {"t": float(meta["t"]), "step_count": int(meta["step_count"]), "wall_s": float(meta.get("wall_s", 0)),
                 "run_options": meta.get("run_options"), "die_points": meta["die_points"],
                 "reference_fresh": True}  # fmt: skip
        self._decompose({"ids": share, "positions": kernel, "arrays": arrays}, where)
        sim = self.sim
        for name, press in sim.presses.items():
            press.set_state(meta["presses"][name])
        if int(meta["capacity"]) > sim.capacity:
            sim.neighbour_search.allocate(int(meta["capacity"]))
        sim.update_neighbours()  # as a single-rank restore does: the lists and L of the restored reference
        sim.reference_fresh = bool(meta.get("reference_fresh", True))
        self.kinetic0 = sim.kinetic0 = float(meta.get("kinetic0", self.kinetic0))

    # ------------------------------------------------------------------ stepping
    def step(self) -> None:
        """One time step on every rank; a rank that stops (NaN, J <= 0) stops them all."""
        error: SimulationError | None = None
        try:
            self.sim.step()
        except SimulationError as err:
            error = err
        if self.comm.any(error is not None):
            raise error or SimulationError("another rank stopped the run (its message is in its output).")
        self._redecompose_if_needed()

    def run(self, steps: int) -> None:
        """``steps`` time steps."""
        for _ in range(steps):
            self.step()

    # ------------------------------------------------------------------ what the run gives
    @property
    def t(self) -> float:
        """Time [s]."""
        return self.sim.t

    @property
    def step_count(self) -> int:
        """Steps taken."""
        return self.sim.step_count

    def energies(self) -> dict[str, float]:
        """The energy ledger of the whole body [J] (:meth:`Simulation.energies`)."""
        return self.sim.energies()

    def die_reaction(self, name: str) -> np.ndarray:
        """Force [N] of the whole body on die ``name`` over the last step."""
        return self.sim.die_reaction(name)

    def reaction(self, name: str) -> np.ndarray:
        """Force [N] exerted on the whole body by the prescribed-velocity set ``name`` over the last step."""
        if name not in self.prescribed_masks:
            raise InputError(f"no prescribed-velocity set '{name}': the sets are {list(self.prescribed_masks)}.")
        mine = self.prescribed_masks[name][self.ids] & (self.owner == self.comm.rank)
        return self.comm.sum(np.sum(self.sim.state.reaction.numpy()[mine], axis=0))

    def gather(self, arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Per-row arrays of this rank's rows, their owned rows from every rank put together in the body's order
        (on every rank)."""
        mine = {k: v[self.owned_rows] for k, v in arrays.items()}
        parts = self.comm.allgather((self.ids[self.owned_rows], mine))
        order = np.argsort(np.concatenate([p[0] for p in parts]))
        return {k: np.concatenate([p[1][k] for p in parts])[order] for k in arrays}

    def state(self) -> dict[str, np.ndarray]:
        """Host copies of every particle array of the whole body, in the body's order (and, in a hot run, the
        temperature field's committed arrays, prefixed ``heat_``)."""
        arrays = self.sim.state.numpy()
        if self.sim.heat is not None:
            arrays.update({f"heat_{k}": v for k, v in self.sim.heat.committed().items()})
        return self.gather(arrays)

    def snapshot(self) -> dict[str, object]:
        """The whole run's snapshot, as :meth:`Simulation.snapshot` writes it for one rank (the body's order), so
        that a run on any number of ranks, one included, continues from it."""
        local = checkpoint.snapshot(self.sim)
        rows = {k: v for k, v in local["arrays"].items() if k.startswith(("state_", "die_force_", "heat_"))}
        arrays = self.gather(rows)
        meta = dict(local["meta"])
        meta["particles"] = self.body.count
        meta["capacity"] = int(self.comm.max(meta["capacity"]))
        meta["wall_s"] = self.comm.max(meta["wall_s"])
        return {"meta": meta, "arrays": arrays}

    def checkpoint(self, path: str | Path) -> None:
        """Write the whole run's checkpoint to ``path`` (.npz) from rank 0 (every rank calls it)."""
        snap = self.snapshot()
        if self.comm.rank == 0:
            checkpoint.write(path, snap)
        self.comm.allgather(None)  # written before any rank goes on

    def halo_bytes(self) -> int:
        """Bytes this rank has sent to the others in halo exchanges since its last decomposition."""
        return self.sim.integrator.halo.bytes_sent
