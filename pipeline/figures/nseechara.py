"""Fig. nseechara: stiffness and torque of the NSEE, exact law and eq. (mac).

Reads results/nseechara.csv.
"""

from pipeline.figures import style


def draw(params, results):
    c = style.columns(results / "nseechara.csv")
    fig = style.figure(3.6)
    ax_k, ax_t = fig.subplots(2, 1, sharex=True)
    ax_k.plot(c["theta_rad"], c["k_exact_Nm_per_rad"], label=r"exact, eq. (kns)")
    ax_k.plot(c["theta_rad"], c["k_maclaurin_Nm_per_rad"], "--", label=r"Maclaurin law, eq. (mac)")
    ax_k.set_ylabel(r"stiffness $k_{ns}$ [N m/rad]")
    ax_k.legend(loc="upper left")
    ax_t.plot(c["theta_rad"], c["tau_exact_Nm"], label=r"exact, eq. (tns)")
    ax_t.plot(c["theta_rad"], c["tau_maclaurin_Nm"], "--", label=r"Maclaurin law, eq. (mac)")
    ax_t.set_xlabel(r"deflection $\theta$ [rad]")
    ax_t.set_ylabel(r"torque $\tau_{ns}$ [N m]")
    ax_t.legend(loc="upper left")
    ax_t.set_xlim(c["theta_rad"][0], c["theta_rad"][-1])
    return {"nseechara": fig}


if __name__ == "__main__":
    style.main(draw)
