# Table of contents of the companion book (jb-book format); `repro book` builds it.
format: jb-book
root: intro
parts:
  - caption: The models
    chapters:
      - file: models
  - caption: The examples of Section V
    chapters:
      - file: brockett
      - file: so3
      - file: brockett_interacting
      - file: sphere_interacting
      - file: studies
  - caption: Verification
    chapters:
      - file: checks
      - file: convergence
      - file: verification
      - file: audit
      - file: errata
  - caption: The package
    chapters:
      - file: own_swarm
      - file: api
      - file: performance
