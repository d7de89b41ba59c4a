//! Calling a ROS 2 service with a deadline, without an async runtime: what a test peer
//! or a small tool needs to read the node's parameters or flip its toggle.

use futures::future::{Either, select};
use ros2_client::{Client, Message, Node};
use std::time::Duration;

/// Calls `client` with `request`: waits for the service to appear, sends, and waits for
/// the response, all within `timeout`.
///
/// # Errors
/// The deadline passed, or the middleware failed.
pub fn call<Req, Resp>(
    node: &Node,
    client: &Client<Req, Resp>,
    request: Req,
    timeout: Duration,
) -> Result<Resp, String>
where
    Req: Message + Clone + 'static,
    Resp: Message + 'static,
{
    let (tx, rx) = futures::channel::oneshot::channel::<()>();
    std::thread::spawn(move || {
        std::thread::sleep(timeout);
        let _ = tx.send(());
    });
    let work = Box::pin(async {
        client.wait_for_service(node).await;
        client.async_call_service(request).await
    });
    match futures::executor::block_on(select(work, rx)) {
        Either::Left((Ok(resp), _)) => Ok(resp),
        Either::Left((Err(e), _)) => Err(format!("service call: {e:?}")),
        Either::Right(_) => Err(format!("no response within {} s", timeout.as_secs_f64())),
    }
}
