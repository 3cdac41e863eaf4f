"""Shape corpora for training and evaluating on many objects.

A seeded procedural generator of watertight, graspable objects (5-15 cm) in nineteen
families, with deterministic train / val / test splits generated on demand, and mesh
folders as corpora::

    from drake_tactile.shapes import ShapeCorpus, load_objects_spec

    corpus = ShapeCorpus.procedural(seed=0)        # train 4000, val 200, test 500
    shape = corpus.split("test")[37]               # generates this shape only
    shape.name, shape.family, shape.mesh           # "test_0037_...", trimesh in frame O
    shape.write("out/meshes")                      # -> out/meshes/test_0037_....obj
    shapes = load_objects_spec("corpus:test:50")   # the first 50 test shapes
    folder = ShapeCorpus.from_folder("my_meshes/", size=0.12)

See docs/shape_corpus.md and ``drake-tactile corpus --help``.
"""

from drake_tactile.shapes.corpus import (
    DEFAULT_SIZE_RANGE,
    DEFAULT_SIZES,
    FOLDER_SPLIT,
    MAX_FACES,
    SPLITS,
    CorpusShape,
    CorpusSplit,
    ShapeCorpus,
    corpus_shape_mesh,
    is_objects_spec,
    load_fitted_mesh,
    load_mesh_objects,
    load_objects_spec,
    mesh_category,
    mesh_files,
    procedural_shapes,
    solid_problem,
)
from drake_tactile.shapes.families import (
    ALL_FAMILIES,
    CLASSIC_FAMILIES,
    NEW_FAMILIES,
    check_family,
    family_mesh,
    make_family_shape,
)

__all__ = [
    "ALL_FAMILIES",
    "CLASSIC_FAMILIES",
    "DEFAULT_SIZES",
    "DEFAULT_SIZE_RANGE",
    "FOLDER_SPLIT",
    "MAX_FACES",
    "NEW_FAMILIES",
    "SPLITS",
    "CorpusShape",
    "CorpusSplit",
    "ShapeCorpus",
    "check_family",
    "corpus_shape_mesh",
    "family_mesh",
    "is_objects_spec",
    "load_fitted_mesh",
    "load_mesh_objects",
    "load_objects_spec",
    "make_family_shape",
    "mesh_category",
    "mesh_files",
    "procedural_shapes",
    "solid_problem",
]
