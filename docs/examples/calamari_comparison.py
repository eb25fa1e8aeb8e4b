# %% [markdown]
# # The paper's Calamari comparison, from Python
#
# Whitehouse & Culler (2002) calibrate the acoustic ranging of the 32-node
# Calamari testbed and compare five ways of doing it: no calibration, one
# uniform correction for every device, the iterative method (each device
# against one reference), the mean method and the joint fit of every
# device's parameters at once.  This script does the same with the
# `macrocal` Python package: simulate the testbed, compare the methods, and
# look at the joint fit's parameters.  It is plain Python with `# %%` cells
# (Jupyter, VS Code and Spyder run them one at a time); the tests run it
# whole.
#
# Run it from the checkout after building:
#
#     PYTHONPATH=build/release/python /usr/bin/python3 docs/examples/calamari_comparison.py

# %%
import macrocal

print("macrocal", macrocal.__version__)

# %% [markdown]
# ## The testbed
#
# `simulate("calamari")` makes the paper's 32 nodes on a grid, each with a
# transmitter and a receiver whose start-up delay, volume and sensitivity,
# frequency and orientation differ, and every node ranging every other: 992
# directed pairs, distances in cm.  The same seed gives the same data (here
# seed 5, the bundled `examples/calamari/calamari-seed5.csv`).

# %%
sim = macrocal.simulate("calamari", seed=5)
obs = sim.observations
print(obs.head())
print(len(obs), "observations of", obs["transmitter"].nunique(), "nodes")

# %% [markdown]
# ## The five methods
#
# `compare` fits every method on all pairs ("train") and in 5-fold
# cross-validation over transmitter→receiver pairs ("heldout"): a method
# that fits its own data but does not generalise shows it there.  The error
# is the calibrated distance minus the true one; avg_rel_error is the mean
# of |error| / truth.

# %%
methods = ["none", "uniform", "iterative", "mean", "joint"]
table = macrocal.compare(obs, model="tof", unit="cm", methods=methods)
columns = ["method", "train_avg_rel_error", "train_rmse", "train_max_abs_error",
           "heldout_avg_rel_error", "heldout_rmse", "heldout_max_abs_error"]
shown = table[columns].copy()
for c in ("train_avg_rel_error", "heldout_avg_rel_error"):
    shown[c] = (100 * shown[c]).round(1)
print(shown.to_string(index=False, float_format=lambda v: f"{v:.2f}"))
print()
print(table.attrs["text"])

# %% [markdown]
# The paper reports 74.6 / 21 / 19.7 / 16.0 / 10.1 % average relative error
# on its hardware; the simulator was tuned to land there.  The joint fit is
# the best on held-out pairs as well as on the data fitted.

# %%
best = table.loc[table["heldout_avg_rel_error"].idxmin(), "method"]
print("best held-out:", best)

# %% [markdown]
# ## The joint fit's parameters
#
# Every node has four parameters: the transmitter's and the receiver's bias
# (a start-up delay, as a distance) and gain (their shares of the distance
# scale, ½ each for an ideal pair).  The data fix them only up to the
# gauge: adding c to every transmitter bias and subtracting it from every
# receiver bias changes no prediction, so the fit declares sum-to-zero and
# says so.  `parameters` is the long table (value ± sigma and status),
# `parameters_wide` one row per node.

# %%
fit = macrocal.fit(obs, model="tof", unit="cm", method="joint")
print(fit)
print(fit.parameters.head(8).to_string(index=False))
wide = fit.parameters_wide
print(wide[["device", "tx_bias", "tx_bias_sigma", "tx_gain", "rx_gain"]]
      .head(8).to_string(index=False))
print("statistics: RMS residual %.3f cm, chi2/dof %.1f on %d degrees of freedom"
      % (fit.statistics["rms_residual"], fit.statistics["reduced_chi2"],
         fit.statistics["degrees_of_freedom"]))
for component in fit.json["gauge"]["components"]:
    print("gauge:", component["devices"], "devices, fixed directions",
          component["directions"])

# %% [markdown]
# The simulator's true parameters (`sim.truth`) are those of the paper's
# eq. (6), with frequency and orientation effects, not of the linear model
# fitted here, so they are not compared one for one.  What the estimates
# say by themselves: which transmitters are slowest to start (the largest
# bias), and how well each is known (sigma, scaled by chi2/dof).

# %%
slowest = wide.reindex(wide["tx_bias"].sort_values(ascending=False).index)
print(slowest[["device", "tx_bias", "tx_bias_sigma"]].head(3)
      .to_string(index=False))
print("median sigma: tx_bias %.2f cm, tx_gain %.4f"
      % (wide["tx_bias_sigma"].median(), wide["tx_gain_sigma"].median()))

# %% [markdown]
# ## Calibrated distances
#
# `apply` adds the calibrated distance to every reading; the residuals of
# the fit are in `fit.residuals`.

# %%
calibrated = macrocal.apply(fit, obs)
err = calibrated["calibrated"] - calibrated["truth"]
print("calibrated - truth: mean |error| %.2f cm, RMS %.2f cm"
      % (err.abs().mean(), (err ** 2).mean() ** 0.5))
print("largest residuals:")
print(fit.residuals.reindex(fit.residuals["residual"].abs()
                            .sort_values(ascending=False).index)
      .head(5)[["transmitter", "receiver", "measured", "truth", "residual"]]
      .to_string(index=False))
