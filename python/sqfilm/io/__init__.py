"""Files: run files (HDF5 trajectories with checkpoints), the recorder that writes them, mesh export.

* :mod:`.h5io` — the run-file layout, its writer and readers;
* :mod:`.recorder` — the rows of a probe or fall in memory, on disk and on the progress bar;
* :mod:`.export` — film snapshots as VTU / PLY / OBJ meshes (meshio);
* :mod:`.outputs` — every output of every command: checked before any work, never replaced unless
  asked, written whole (temporary name, then rename), one writer per file (a lock).
"""
