//! placeholder
#[allow(missing_docs)]
pub struct CurveDistanceTable;
#[allow(missing_docs)]
pub enum CurveKind {
    Dubins,
    ReedsShepp,
}
#[allow(missing_docs)]
pub struct TableConfig;
