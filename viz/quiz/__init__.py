"""Predict mode: questions made from a query's recorded trace, their grading,
the terminal quiz (``rayviz quiz``) and seeded exercises.

- :mod:`viz.quiz.questions`: :class:`~viz.quiz.questions.Question` and
  :func:`~viz.quiz.questions.questions_for` (the question set of one query);
- :mod:`viz.quiz.asks`: the questions each kind of traversal step raises ((:mod:`viz.quiz.choices`: their choices);
- :mod:`viz.quiz.grade`: a score per kind of question and overall;
- :mod:`viz.quiz.terminal`: asking on stdin;
- :mod:`viz.quiz.seeds`: a new ray (and scene) per seed, the same exercise for the same seed.
"""
