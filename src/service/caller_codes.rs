//! The transport's own refusals in the codes the service documents: tonic answers a message
//! that does not decode with INTERNAL and one over the size limit with OUT_OF_RANGE, but both
//! are the caller's doing, so they leave as INVALID_ARGUMENT and RESOURCE_EXHAUSTED (INTERNAL
//! stays the server's own faults). Such refusals come before any handler runs, as a
//! headers-only answer, so rewriting the `grpc-status` header is enough.

use std::future::Future;
use std::pin::Pin;
use std::task::{Context, Poll};
use tonic::codegen::http;

/// Wraps every service of the server in [`CallerCodes`].
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct CallerCodesLayer;

impl<S> tower_layer::Layer<S> for CallerCodesLayer {
    type Service = CallerCodes<S>;
    fn layer(&self, inner: S) -> CallerCodes<S> {
        CallerCodes { inner }
    }
}

/// A service whose transport refusals carry the caller's codes.
#[derive(Debug, Clone)]
pub(crate) struct CallerCodes<S> {
    inner: S,
}

impl<S, In, Out> tower_service::Service<http::Request<In>> for CallerCodes<S>
where
    S: tower_service::Service<http::Request<In>, Response = http::Response<Out>>,
    S::Future: Send + 'static,
{
    type Response = http::Response<Out>;
    type Error = S::Error;
    type Future = Pin<Box<dyn Future<Output = Result<Self::Response, S::Error>> + Send>>;

    fn poll_ready(&mut self, cx: &mut Context<'_>) -> Poll<Result<(), S::Error>> {
        self.inner.poll_ready(cx)
    }

    fn call(&mut self, request: http::Request<In>) -> Self::Future {
        let answer = self.inner.call(request);
        Box::pin(async move {
            let mut response = answer.await?;
            remap(response.headers_mut());
            Ok(response)
        })
    }
}

/// gRPC status codes, as their header values.
const INVALID_ARGUMENT: &str = "3";
const RESOURCE_EXHAUSTED: &str = "8";
const OUT_OF_RANGE: &str = "11";
const INTERNAL: &str = "13";

/// The caller's code for a transport refusal, if `headers` carry one.
fn remap(headers: &mut http::HeaderMap) {
    let (Some(code), Some(message)) = (headers.get("grpc-status"), headers.get("grpc-message"))
    else {
        return;
    };
    // The message is percent-encoded; its first words are enough to tell.
    let message = message.to_str().unwrap_or_default().replace("%20", " ");
    let code = code.to_str().unwrap_or_default();
    let to = if code == INTERNAL && message.starts_with("failed to decode") {
        INVALID_ARGUMENT
    } else if code == OUT_OF_RANGE && message.contains("message length too large") {
        RESOURCE_EXHAUSTED
    } else {
        return;
    };
    headers.insert("grpc-status", http::HeaderValue::from_static(to));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn headers(code: &'static str, message: &'static str) -> http::HeaderMap {
        let mut h = http::HeaderMap::new();
        h.insert("grpc-status", http::HeaderValue::from_static(code));
        h.insert("grpc-message", http::HeaderValue::from_static(message));
        h
    }

    #[test]
    fn only_the_transports_refusals_change_code() {
        for (code, message, expected) in [
            (
                INTERNAL,
                "failed%20to%20decode%20Protobuf%20message",
                INVALID_ARGUMENT,
            ),
            (
                OUT_OF_RANGE,
                "Error,%20decoded%20message%20length%20too%20large",
                RESOURCE_EXHAUSTED,
            ),
            (INTERNAL, "the%20planning%20worker%20failed", INTERNAL),
            (OUT_OF_RANGE, "something%20else", OUT_OF_RANGE),
        ] {
            let mut h = headers(code, message);
            remap(&mut h);
            assert_eq!(h["grpc-status"], expected, "{message}");
        }
    }
}
