# Table of contents (jb-book format).
format: jb-book
root: intro
parts:
  - caption: Chapters
    numbered: true
    chapters:
      - file: chapters/01_spring_mass
      - file: chapters/02_nonzero_target
      - file: chapters/03_misconception_end_condition
      - file: chapters/04_misconception_arrival_time
      - file: chapters/05_misconception_desired_velocity
      - file: chapters/06_discrete_simulation
      - file: chapters/06b_stable_pd
      - file: chapters/07_tracking
      - file: chapters/08_boundary_value
      - file: chapters/09_articulated
      - file: chapters/10_engine_springs
  - caption: Lab
    chapters:
      - file: lab/pd_lab
  - caption: Exercises
    chapters:
      - file: exercises/01_spring_mass_exercises
      - file: exercises/02_nonzero_target_exercises
      - file: exercises/03_end_condition_exercises
      - file: exercises/04_arrival_time_exercises
      - file: exercises/05_desired_velocity_exercises
      - file: exercises/06_discrete_simulation_exercises
      - file: exercises/07_tracking_exercises
      - file: exercises/08_boundary_value_exercises
      - file: exercises/09_articulated_exercises
      - file: exercises/10_engine_springs_exercises
  - caption: Appendix
    chapters:
      - file: appendix/how_pdlib_computes_it
  - caption: Back matter
    chapters:
      - file: bibliography
