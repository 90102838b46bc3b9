"""beyond:design: saturation frequency and bandwidth against torque amplitude.

The saturation frequency of eq. (wsat) for the paper's DF model, the exact
law's DF, the secant of the exact law (the paper's design rule) and the
linear spring that reaches the same largest torque at the same largest
deflection (eqs. ksea-kdes); beside them the physical model's 0 dB
crossing from rest (Table II, reproduced) and its steady-state guaranteed
and best-case bandwidth (harmonic balance), with the band between shaded.

Reads results/design_chart.csv, results/bandwidth.csv, results/table2.csv.
"""


from pipeline.figures import style


def draw(params, results):
    c = style.columns(results / "design_chart.csv")
    bw = style.columns(results / "bandwidth.csv")
    t2 = style.columns(results / "table2.csv")
    fig = style.figure(3.4)
    ax = fig.subplots()
    tau = c["amplitude_Nm"]
    ax.plot(tau, c["df_paper_sat_freq_Hz"], color="tab:orange", label="DF model, eq. (df) at A of eq. (nr)")
    ax.plot(tau, c["df_exact_sat_freq_Hz"], color="tab:orange", linestyle="--", label="DF of the exact law")
    ax.plot(tau, c["secant_sat_freq_Hz"], color="tab:blue", label="secant of eq. (tns) (the paper's sizing)")
    ax.plot(tau, c["linear_spring_sat_freq_Hz"], color="0.4", linestyle=":", label=f"linear spring, k = {c['linear_spring_k_Nm_per_rad'][0]:.1f} N m/rad (eq. kdes)")
    hb = bw["method"] == "multiharmonic"
    a = bw["amplitude_Nm"][hb]
    ax.fill_between(a, bw["guaranteed_Hz"][hb], bw["best_case_Hz"][hb], color="tab:green", alpha=0.15, linewidth=0)
    ax.plot(a, bw["guaranteed_Hz"][hb], "o-", color="tab:green", markersize=3, label="physical, steady state: guaranteed")
    ax.plot(a, bw["best_case_Hz"][hb], "s--", color="tab:green", markersize=3, markerfacecolor="none", label="physical, steady state: best case")
    phys = t2["model"] == "physical"
    ax.plot(t2["amplitude_Nm"][phys], t2["reproduced_Hz"][phys], "x", color="tab:purple", label="physical, from rest (Table II)")
    ax.set_xlabel(r"torque amplitude $A_\tau$ [N m]")
    ax.set_ylabel("frequency [Hz]")
    ax.set_xlim(0.0, tau.max())
    ax.set_ylim(0.0, None)
    fig.legend(loc="outside lower center", ncol=2, fontsize=5.5)
    return {"design": fig}


if __name__ == "__main__":
    style.main(draw)
