//! Ellipsoids and their shadows: the shapes the indices describe (DRMEs, DMEs) and the pictures
//! draw, in plain nalgebra.

use nalgebra::{DMatrix, Matrix2, Matrix3, Vector2, Vector3};

/// An ellipsoid in space: the image of the unit ball under a 3×n matrix A, moved to `centre`.
#[derive(Debug, Clone, PartialEq)]
pub struct Ellipsoid {
    /// Centre, m/s² (or m/s).
    pub centre: Vector3<f64>,
    /// Semi-axes, largest first.
    pub semi_axes: [f64; 3],
    /// Unit directions of the semi-axes.
    pub axes: [Vector3<f64>; 3],
    /// A Aᵀ: the shape, whose projections are the ellipse's shadows.
    pub shape: Matrix3<f64>,
}

/// An ellipse in a plane: a drawing of an ellipsoid's shadow.
#[derive(Debug, Clone, PartialEq)]
pub struct Ellipse {
    /// Centre, in the plane's two coordinates.
    pub centre: Vector2<f64>,
    /// Semi-axes, largest first.
    pub semi_axes: [f64; 2],
    /// Unit directions of the semi-axes.
    pub axes: [Vector2<f64>; 2],
}

/// A plane of world axes, for projections: its two axes (0 = x, 1 = y, 2 = z).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Plane(pub usize, pub usize);

impl Plane {
    /// The y–z plane of planar arms (the side view).
    pub const YZ: Plane = Plane(1, 2);
    /// The x–z plane (the front view).
    pub const XZ: Plane = Plane(0, 2);
    /// The x–y plane (the top view).
    pub const XY: Plane = Plane(0, 1);

    /// The two coordinates of `p` in this plane.
    pub fn of(self, p: &Vector3<f64>) -> Vector2<f64> {
        Vector2::new(p[self.0], p[self.1])
    }
}

impl Ellipsoid {
    /// The image of the unit ball under the 3×n matrix `a`, centred at `centre`.
    pub fn of(a: &DMatrix<f64>, centre: Vector3<f64>) -> Ellipsoid {
        let shape: Matrix3<f64> = Matrix3::from_iterator((a * a.transpose()).iter().copied());
        let eig = shape.symmetric_eigen();
        let mut order = [0usize, 1, 2];
        order.sort_by(|&x, &y| eig.eigenvalues[y].total_cmp(&eig.eigenvalues[x]));
        Ellipsoid {
            centre,
            semi_axes: order.map(|i| eig.eigenvalues[i].max(0.0).sqrt()),
            axes: order.map(|i| eig.eigenvectors.column(i).into_owned()),
            shape,
        }
    }

    /// Its shadow on `plane` (the projection of every point of the ellipsoid).
    pub fn project(&self, plane: Plane) -> Ellipse {
        let (a, b) = (plane.0, plane.1);
        let s = Matrix2::new(
            self.shape[(a, a)],
            self.shape[(a, b)],
            self.shape[(b, a)],
            self.shape[(b, b)],
        );
        let eig = s.symmetric_eigen();
        let order = if eig.eigenvalues[0] >= eig.eigenvalues[1] {
            [0, 1]
        } else {
            [1, 0]
        };
        Ellipse {
            centre: plane.of(&self.centre),
            semi_axes: order.map(|i| eig.eigenvalues[i].max(0.0).sqrt()),
            axes: order.map(|i| eig.eigenvectors.column(i).into_owned()),
        }
    }
}
