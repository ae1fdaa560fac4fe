"""`cfsim identify`: fit named plant parameters to flight logs through the in-process backend.

noise.py estimates each channel's noise floor from the log's hover; problem.py turns a parameter vector into
weighted residuals (one in-process flight per log); fit.py runs scipy.optimize.least_squares with the
Jacobian's columns in parallel processes, and reports standard errors, correlations, in-sample and
cross-validated RMSE; paramsfile.py is the params.json format that `cfsim run`, `cfsim validate` and
`cfsim build --params` read.
"""
