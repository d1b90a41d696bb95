"""Exercise tooling: student versions of the exercise notebooks and a grader for instructors.

``python -m pdlib.exercises student exercises/ -o DIR`` writes the student versions;
``python -m pdlib.exercises grade DIR`` grades a folder (or an LMS's zip) of submitted notebooks
and writes reports and gradebooks (:mod:`.intake`, :mod:`.gradebooks`, :mod:`.overrides`);
``gradescope`` writes a Gradescope autograder (:mod:`.gradescope`) and ``make publish`` a GitHub
Classroom template (:mod:`.classroom`). The checks that the notebooks call live in
:mod:`pdlib.checks`.

The package imports none of its modules, so that the kernel each submission runs in
(:mod:`.startup`) starts without the grader's own libraries (nbformat and its schema validator
take longer to import than the kernel takes to start); the student versions are in
:mod:`.student`.
"""
