"""Fig. 5 (fig:nseechara): stiffness and torque of the NSEE, exact law and eq. (10).

(a) the tangent stiffness k_ns of eq. (9) and of eq. (10); (b) the torque
of eq. (8) and of eq. (10), over the design range.
"""

from pipeline.figures import style

LABEL = "fig:nseechara"
READS = ("nseechara.csv",)
ABOUT = "(a) stiffness and (b) torque, exact law and eq. (mac)"


def draw(params, results):
    c = style.read_columns(results / "nseechara.csv")
    fig = style.figure(3.4)
    ax_k, ax_t = fig.subplots(2, 1, sharex=True)
    ax_k.plot(c["theta_rad"], c["k_exact_Nm_per_rad"], label=f"exact, eq. {style.eq('kns')}")
    ax_k.plot(c["theta_rad"], c["k_maclaurin_Nm_per_rad"], "--", label=f"approximate law, eq. {style.eq('mac')}")
    ax_k.set_ylabel(r"stiffness $k_{ns}$ [N m/rad]")
    ax_k.legend(loc="upper left")
    ax_t.plot(c["theta_rad"], c["tau_exact_Nm"], label=f"exact, eq. {style.eq('tns')}")
    ax_t.plot(c["theta_rad"], c["tau_maclaurin_Nm"], "--", label=f"approximate law, eq. {style.eq('mac')}")
    ax_t.set_xlabel(r"deflection $\theta$ [rad]")
    ax_t.set_ylabel(r"torque $\tau_{ns}$ [N m]")
    ax_t.legend(loc="upper left")
    ax_t.set_xlim(c["theta_rad"][0], c["theta_rad"][-1])
    style.panel_labels([ax_k, ax_t], x=-0.02, y=1.02)
    return {"nseechara": fig}


if __name__ == "__main__":
    style.main(draw)
