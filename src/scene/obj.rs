//! OBJ/MTL loading (skeleton).
