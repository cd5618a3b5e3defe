//! Dynamic point obstacles from sensors, kept beside (never inside) the static map.
//!
//! Validating a cloud is O(N). Checks do not search the points: a request rasterises them
//! once onto its map ([`super::PointOverlay`]). The k-d tree behind the nearest-point queries
//! here is built on the first such query only.

use crate::geometry::Point2;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use std::sync::OnceLock;
use thiserror::Error;

// Coordinates beyond this magnitude (m) are rejected: no map is that large and the tree
// reserves the largest float values.
use crate::geometry::MAX_WORLD_COORDINATE as MAX_OBSTACLE_COORDINATE;

/// Why a point cloud was rejected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ObstacleError {
    /// A coordinate is NaN or infinite.
    #[error("obstacle point {index} ({x:?}, {y:?}) is not finite")]
    NonFinite {
        /// Position in the input.
        index: usize,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
    },
    /// A coordinate is absurdly far away.
    #[error("obstacle point {index} ({x:?}, {y:?}) has a coordinate beyond ±1e7 m")]
    OutOfRange {
        /// Position in the input.
        index: usize,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
    },
}

/// A set of world points (m), each blocking the map cell that contains it in collision
/// checks (see [`super::PointOverlay`]).
pub struct PointObstacles {
    points: Vec<[f64; 2]>,
    /// Built on the first nearest-point query; `None` inside when the set is empty.
    tree: OnceLock<Option<ImmutableKdTree<f64, 2>>>,
}

impl std::fmt::Debug for PointObstacles {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PointObstacles")
            .field("len", &self.points.len())
            .finish()
    }
}

impl PointObstacles {
    /// Validates world points (m), in O(N). Empty input gives an empty set.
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
        Ok(Self {
            points: raw,
            tree: OnceLock::new(),
        })
    }

    /// The k-d tree, built on first call; `None` for an empty set, or if the tree refuses the
    /// points (the queries then scan them).
    fn tree(&self) -> Option<&ImmutableKdTree<f64, 2>> {
        self.tree
            .get_or_init(|| {
                if self.points.is_empty() {
                    return None;
                }
                ImmutableKdTree::new_from_slice(&self.points).ok()
            })
            .as_ref()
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

    /// Distance (m) from `p` to the nearest point; infinite when the set is empty. The first
    /// query builds a k-d tree (O(N log N)), which later ones search.
    #[inline]
    pub fn nearest_distance(&self, p: Point2) -> f64 {
        match self.tree() {
            None => self
                .points()
                .fold(f64::INFINITY, |m, q| m.min(q.distance(p))),
            Some(t) => t
                .query(&[p.x, p.y])
                .nearest_one::<SquaredEuclidean<f64>>()
                .execute()
                .distance
                .sqrt(),
        }
    }

    /// True when some point within `radius` (m) of `centre` satisfies `hit`. Allocates nothing
    /// once the k-d tree is built (by the first query).
    pub fn any_within(
        &self,
        centre: Point2,
        radius: f64,
        mut hit: impl FnMut(Point2) -> bool,
    ) -> bool {
        let Some(t) = self.tree() else {
            return self
                .points()
                .any(|q| q.distance(centre) <= radius && hit(q));
        };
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
