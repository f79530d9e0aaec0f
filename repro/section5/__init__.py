"""The Simulations section (Section V) as one layer: its mode, its runs, its figures and tables.

This layer sits above the examples (configurations and runners), plotting (figures that read
results) and the sweep machinery (keyed, cached tasks), and below the commands and the book:

* :mod:`.mode` resolves quick/full once into the number of agents and the seeds of every figure,
  number and study;
* :mod:`.runs` makes one (example, seed) run a keyed task of the sweep cache (``section5-run``);
* :mod:`.studies` turns runs into the numbers table and the parameter studies;
* :mod:`.registry` lists the paper's figures and the tables once, each with its example, seeds,
  draw function and book page;
* :mod:`.reproduce` is ``repro reproduce``: runs, figures, tables, manifest, reference data.
"""

from .mode import Mode

__all__ = ["Mode"]
