"""One module per experiment of the study: plan, measure, claims, report and figures."""
