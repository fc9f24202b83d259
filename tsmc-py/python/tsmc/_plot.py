"""The paper's Figures 2–4 of a :class:`tsmc.Result`, with matplotlib."""

from __future__ import annotations

from typing import Any, List, Sequence


def figures(r: Any, what: Sequence[str]) -> List[Any]:
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("Result.plot needs matplotlib: pip install matplotlib") from e
    out = []
    joints = r.e.shape[1]

    def per_joint(values: Any, label: str, title: str) -> Any:
        fig, axes = plt.subplots(joints, 1, sharex=True, squeeze=False)
        for j in range(joints):
            axes[j, 0].plot(r.t, values[:, j])
            axes[j, 0].set_ylabel(label.format(j + 1))
        axes[-1, 0].set_xlabel("t (s)")
        fig.suptitle(title)
        return fig

    for name in what:
        if name == "errors":
            # as the CLI's fig2.png: the errors, and |e| on a log scale under them (the
            # panel that shows whether an error reaches numerical zero); an exact zero
            # has no logarithm and is left out of its curve
            import numpy as np

            fig, (lin, log) = plt.subplots(2, 1, sharex=True)
            for j in range(joints):
                lin.plot(r.t, r.e[:, j], label=f"e{j + 1}")
                a = np.abs(r.e[:, j])
                log.semilogy(r.t, np.where(a > 0, a, np.nan), label=f"|e{j + 1}|")
            lin.set_ylabel("e (rad)")
            lin.legend(fontsize="small")
            log.set_ylabel("|e| (rad)")
            log.set_title("tracking errors, log scale", fontsize="small")
            log.set_xlabel("t (s)")
            fig.suptitle("Fig. 2: tracking errors")
        elif name == "torques":
            fig = per_joint(r.tau, "tau{} (N m)", "Fig. 3: control torques")
        elif name == "parameters":
            fig, ax = plt.subplots()
            truth = r.summary["true_parameters"]
            for i in range(r.a_hat.shape[1]):
                (line,) = ax.plot(r.t, r.a_hat[:, i], label=f"a{i + 1}")
                ax.axhline(truth[i], color=line.get_color(), linestyle="--", linewidth=0.8)
            ax.set_xlabel("t (s)")
            ax.legend(ncol=4, fontsize="small")
            fig.suptitle("Fig. 4: estimates (dashed: true values)")
        else:
            raise ValueError(f"`what`: {name!r} given, must be 'errors', 'torques' or 'parameters'")
        out.append(fig)
    return out
