"""Few-shot skills: fit composition weights to a handful of demonstrations, and the DSE recipe.

- :mod:`~motioncomp.fit.objective`: MMD of a composition's samples to the demonstrations, with
  common random numbers (the same noise for every candidate weight);
- :mod:`~motioncomp.fit.optimise`: the optimiser (bounded Brent on the 1-D blend simplex,
  Nelder-Mead beyond) under an evaluation budget, with its trace;
- :mod:`~motioncomp.fit.fewshot`: a policy fine-tuned on the demonstrations from a base policy;
- :mod:`~motioncomp.fit.policies`: the same for trained policies in run directories, FIT.json
  files and their content hashes (``motioncomp fit``, ``compose --weights-from``).
"""
