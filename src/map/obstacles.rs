//! Dynamic point obstacles from sensors, kept in a k-d tree beside (never inside) the
//! static map.

use crate::geometry::Point2;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use thiserror::Error;

/// Coordinates beyond this magnitude (m) are rejected: no map is that large and the tree
/// reserves the largest float values.
pub(crate) const MAX_OBSTACLE_COORDINATE: f64 = 1e9;

/// Why a point cloud was rejected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ObstacleError {
    /// A coordinate is NaN or infinite.
    #[error("obstacle point {index} ({x}, {y}) is not finite")]
    NonFinite {
        /// Position in the input.
        index: usize,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
    },
    /// A coordinate is absurdly far away.
    #[error("obstacle point {index} ({x}, {y}) is farther than 1e9 m from the origin")]
    OutOfRange {
        /// Position in the input.
        index: usize,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
    },
    /// The k-d tree could not be built.
    #[error("obstacle k-d tree could not be built: {0}")]
    Build(String),
}

/// A set of world points (m) treated as zero-size obstacles.
pub struct PointObstacles {
    points: Vec<[f64; 2]>,
    tree: Option<ImmutableKdTree<f64, 2>>,
}

impl std::fmt::Debug for PointObstacles {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PointObstacles")
            .field("len", &self.points.len())
            .finish()
    }
}

impl PointObstacles {
    /// Builds the tree from world points (m). Empty input gives an empty set.
    pub fn new(points: &[Point2]) -> Result<Self, ObstacleError> {
        let mut raw = Vec::with_capacity(points.len());
        for (index, p) in points.iter().enumerate() {
            let (x, y) = (p.x, p.y);
            if !(x.is_finite() && y.is_finite()) {
                return Err(ObstacleError::NonFinite { index, x, y });
            }
            if x.abs() > MAX_OBSTACLE_COORDINATE || y.abs() > MAX_OBSTACLE_COORDINATE {
                return Err(ObstacleError::OutOfRange { index, x, y });
            }
            raw.push([x, y]);
        }
        let tree = if raw.is_empty() {
            None
        } else {
            Some(
                ImmutableKdTree::new_from_slice(&raw)
                    .map_err(|e| ObstacleError::Build(format!("{e:?}")))?,
            )
        };
        Ok(Self { points: raw, tree })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// The points, in the order given (m).
    pub fn points(&self) -> impl Iterator<Item = Point2> + '_ {
        self.points.iter().map(|&[x, y]| Point2::new(x, y))
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Distance (m) from `p` to the nearest point; infinite when the set is empty.
    #[inline]
    pub fn nearest_distance(&self, p: Point2) -> f64 {
        match &self.tree {
            None => f64::INFINITY,
            Some(t) => t
                .query(&[p.x, p.y])
                .nearest_one::<SquaredEuclidean<f64>>()
                .execute()
                .distance
                .sqrt(),
        }
    }

    /// True when some point within `radius` (m) of `centre` satisfies `hit`. Allocates nothing.
    pub fn any_within(
        &self,
        centre: Point2,
        radius: f64,
        mut hit: impl FnMut(Point2) -> bool,
    ) -> bool {
        let Some(t) = &self.tree else { return false };
        let mut found = false;
        t.query(&[centre.x, centre.y])
            .within::<SquaredEuclidean<f64>>(radius * radius)
            .unsorted()
            .visit(|item| {
                if !found {
                    let [x, y] = self.points[item.item as usize];
                    found = hit(Point2::new(x, y));
                }
            });
        found
    }
}
