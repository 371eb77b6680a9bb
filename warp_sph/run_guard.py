"""RunGuard: what keeps a run recoverable — a device backup of the last good state (taken at every host check), the
blow-up check of the device's error flags, the replay of a failed batch to its first flagged step, and the report.

Simulation owns the time loop; it asks the guard at each host check (check(), then backup()) and, where the state
must go back (a blow-up, a failed open-boundary update), restore().  What a restore gives back beside the device
arrays (time, step and the host-side counts of the run) is handed to the guard with backup() and returned by
restore(): the guard keeps no reference to the Simulation.  The MPI driver uses CollectiveGuard
(warp_sph/parallel/guard.py) with the same interface."""
from __future__ import annotations

import numpy as np
import warp as wp

from warp_sph.kernels.enums import SURFACE_NAMES
from warp_sph.kernels.integrate import ERR_DENSITY, ERR_NAMES

from .errors import SimulationBlowUp
from .state import ERR_RHO_RESET

MAX_LIST_SLOTS = 4096  # Performance.max_neighbours' own upper bound


class RunGuard:
    """RunGuard(solver, device, check_every, model, dim) for one process.

    backup(time, step, host): copy the integrated arrays (all per-particle arrays with open boundaries, where kinds
    and counts change at the checks) and remember time, step and `host` (a dict of host-side state).
    restore() -> (time, step, host): the backed-up state back on the device.
    check(dt): SimulationBlowUp (after restore()) if a particle was flagged since the last check; where the Verlet list
    overflowed, the batch is undone (restore()) and the list grown, and check returns a note (the owner repeats the
    steps; CapacityError past MAX_LIST_SLOTS).  After the restore of a blow-up, on_restore(time, step, host) gives the owner its
    host-side state back, then save_last_good(), a callable returning the path written (or None), keeps the restored
    state on disk."""

    def __init__(self, solver, device, check_every, model, dim, on_restore=None, save_last_good=None):
        self.solver, self.device, self.check_every = solver, device, check_every
        self.model, self.dim, self.save_last_good = model, dim, save_last_good
        self.on_restore = on_restore if on_restore is not None else (lambda time, step, host: None)
        self.last_good_path = None
        self._arrays = None
        self.time, self.step, self._n, self._next_id, self._host = 0.0, 0, 0, 0, {}

    # ------------------------------------------------------------------ backup
    def _live(self):
        st = self.solver.state
        if self.solver.open:  # kinds, masses, ids and the count change at the checks
            return [a for arrays in st.permuted().values() for a in arrays]
        return list(st.integrated())

    def backup(self, time, step, host):
        arrays = self._live()
        if self._arrays is None:
            self._arrays = [wp.clone(a) for a in arrays]
        else:
            for dst, src in zip(self._arrays, arrays, strict=True):
                wp.copy(dst, src)
        self.time, self.step = time, step
        self._n, self._next_id, self._host = self.solver.state.n, self.solver.next_id, dict(host)

    def restore(self):
        for dst, src in zip(self._live(), self._arrays, strict=True):
            wp.copy(dst, src)
        self.solver.state.n, self.solver.next_id = self._n, self._next_id
        sc = self.solver.scratch
        sc.time.assign(np.array([self.time], np.float64))
        sc.step.assign(np.array([self.step], np.int32))
        return self.time, self.step, dict(self._host)

    def root_decides(self, value):
        """The value every process goes on with (one process: its own)."""
        return value

    def keep_last_good(self):
        """Write the current (good) state as last_good.h5 where the run has a folder; its path or None."""
        self.last_good_path = self.save_last_good() if self.save_last_good is not None else None
        return self.last_good_path

    # ------------------------------------------------------------------ check
    def check(self, dt):
        """None where the batch stands; a note where it was undone to grow the Verlet list (the owner repeats it)."""
        sc = self.solver.scratch
        nl = self.solver.nlist
        ov = nl.overflowed() if nl is not None else None
        if ov is not None:  # a truncated list gave wrong sums: whatever the batch flagged, it is redone
            return self.grow_list_and_undo(*ov)
        errs = sc.err_count.numpy()
        if np.any(errs > 0):
            self.replay_and_report(errs, sc.err_index.numpy(), dt)
        return None

    def grow_list_and_undo(self, seen, particle):
        """The batch back to its start with a Verlet list of more slots (1.25x the count seen, a multiple of 8), or,
        past MAX_LIST_SLOTS or the device's memory, CapacityError after the restore with the last good state kept."""
        from .errors import CapacityError

        nl = self.solver.nlist
        what = nl.overflow_message(seen, particle)
        old, new = nl.max_n, 8 * ((int(1.25 * seen) + 7) // 8)
        self.on_restore(*self.restore())
        self.reset_flags()
        try:
            if new > MAX_LIST_SLOTS:
                raise CapacityError(f"{what}; more than {MAX_LIST_SLOTS} slots per particle are refused (particles "
                                    "crowding together: check the run, or set Performance(neighbour_list=False))")
            self.solver.grow_neighbour_list(new)
        except CapacityError as e:
            path = self.keep_last_good()
            raise CapacityError(str(e) + (f"\nlast good state written to {path}" if path else ""),
                                {"list_slots": old, "seen": seen}, path) from None
        return f"{what}: the list now holds {new} per particle, and the last steps are repeated"

    def reset_flags(self):
        sc = self.solver.scratch
        sc.err_count.zero_()
        sc.err_index.fill_(2**31 - 1)
        sc.err_rho.assign(np.array(ERR_RHO_RESET, np.float32))

    def replay_and_report(self, errs, idx, dt):
        """The report of a failed batch (flag counts, the flagged particles' context; where check_every > 1 first
        replayed one step at a time from the backup to the first flagged step), then restore(), last_good.h5 and
        SimulationBlowUp."""
        lines, diag = self.flag_report(errs, idx, "flag(s) (particle-steps since the last check)", "at the check, ")
        first = self._replay_to_first_flag() if self.check_every > 1 else None
        if first is not None:
            step, t, errs1, idx1 = first
            lines1, diag = self.flag_report(errs1, idx1, "particle(s) flagged at that step")
            for d in diag.values():
                d.update(first_step=step, first_time=t)
            lines = ([f"  first flagged at step {step} (t={t:.6g} s; the batch replayed one step at a time):"] + lines1
                     + ["  at the check (the end of the batch):"] + lines)
        restored = self.restore()
        self.reset_flags()
        self.on_restore(*restored)
        path = self.keep_last_good()
        msg = (f"simulation blew up between t={self.time:.6g} s (step {self.step}) and the next check"
               f" (dt={dt:.3g} s):\n" + "\n".join(lines))
        if path:
            msg += f"\nlast good state written to {path}"
        else:
            msg += "\nthe simulation was reset to the last good state (sim.snapshot() returns it)"
        raise SimulationBlowUp(msg, diag, path)

    def _replay_to_first_flag(self):
        """Re-run the failed batch one step at a time from the last good state (a cold path of at most check_every
        steps) and return (step, time, err_count, err_index) at the first step that flags a particle; None when the
        replay does not fail (then the batch's own report stands).  By the end of a batch a NaN has spread (through
        the neighbours and the reorder) and its lowest id says nothing of where it began; at the first flagged step
        the flagged particles are the origin."""
        sc = self.solver.scratch
        self.restore()
        self.reset_flags()
        with wp.ScopedDevice(self.device):
            for _ in range(self.check_every):
                self.solver.run_steps(1)
                errs = sc.err_count.numpy()
                if np.any(errs > 0):
                    return int(sc.step.numpy()[0]), float(sc.time.numpy()[0]), errs, sc.err_index.numpy()
        return None

    # ------------------------------------------------------------------ report
    def flag_report(self, errs, idx, label, when=""):
        """One line (and a diagnostics entry) per error code: how many flags, and the flagged particle of lowest id
        with its position, velocity, density ratio, phase and free-surface context in the current state (`when`
        prefixes that context, e.g. "at the check, ")."""
        st = self.solver.state
        x, v, rp = st.x.numpy(), st.v.numpy(), st.rhop.numpy()
        pid, ph = st.id.numpy(), st.phase.numpy()  # idx holds particle ids (the arrays may be reordered)
        rho0 = np.array([self.model.rho0] + [q.rho0 for q in self.model.phases])
        rng = self.solver.scratch.err_rho.numpy()
        dim = self.dim
        lines, diag = [], {}
        for code, name in enumerate(ERR_NAMES):
            if errs[code] > 0:
                hit = np.nonzero(pid == int(idx[code]))[0]
                extra = (f"; rho/rho0 of the flagged particles in [{rng[0]:.4f}, {rng[1]:.4f}]"
                         if code == int(ERR_DENSITY) else "")
                if len(hit) == 0:  # deleted by an outlet since
                    lines.append(f"  {name}: {errs[code]} {label}; first #{int(idx[code])} (since removed){extra}")
                    diag[name] = {"count": int(errs[code]), "particle": int(idx[code])}
                    continue
                i = int(hit[0])
                ratio = float(1.0 + rp[i] / rho0[ph[i]])
                diag[name] = {"count": int(errs[code]), "particle": int(pid[i]), "x": x[i, :dim].tolist(),
                              "v": v[i, :dim].tolist(), "rho_ratio": ratio}
                where = self._surface_context(i)  # isolated splash or inside the fluid: two different failures
                diag[name].update(where)
                if code == int(ERR_DENSITY):
                    diag[name]["rho_ratio_range"] = [float(rng[0]), float(rng[1])]
                lines.append(f"  {name}: {errs[code]} {label}; first #{pid[i]} at x={np.round(x[i,:dim],5).tolist()} "
                             f"v={np.round(v[i,:dim],4).tolist()} rho/rho0={ratio:.4f} ({when}phase {ph[i]}"
                             + "".join(f", {k.replace('_', ' ')} {val}" for k, val in where.items()) + ")" + extra)
        return lines, diag

    def _surface_context(self, i):
        """Neighbour count, lambda and (where the detection runs) the free-surface class of particle i at the last
        stage of the failed batch."""
        sc, cfg = self.solver.scratch, self.solver.cfg
        out = {"neighbours": int(sc.nneigh.numpy()[i]), "lambda": round(float(sc.lam.numpy()[i]), 3)}
        if cfg.pst and cfg.free_surface:
            c = int(sc.fs.numpy()[i])
            out["free_surface_class"] = SURFACE_NAMES[c] if 0 <= c < len(SURFACE_NAMES) else c
        return out
